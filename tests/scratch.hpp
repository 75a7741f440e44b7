#pragma once
// The folder a test process writes its files in: one per process (ctest runs each test case in
// a process of its own, in parallel), so that two runs of the tests at once never share a
// file. It is removed when the process ends, unless SILO_KEEP_TEST_FILES is set (then its
// path is printed, to look at what a failing test wrote).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace silo::test {

inline const std::filesystem::path& scratch() {
  struct Folder {
    std::filesystem::path path;
    Folder() {
      path = std::filesystem::temp_directory_path() / ("silo_tests_" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Folder() {
      if (std::getenv("SILO_KEEP_TEST_FILES")) {
        std::fprintf(stderr, "test files kept in %s\n", path.c_str());
        return;
      }
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Folder folder;
  return folder.path;
}

// A subfolder of it, created.
inline std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path p = scratch() / name;
  std::filesystem::create_directories(p);
  return p;
}

} // namespace silo::test
