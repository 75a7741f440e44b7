#pragma once
// The silo protocol of the reference study (SPEC section 4): fill, settle, open, warm up,
// record, with re-insertion, clog detection and arch removal, the Janssen profile, logs,
// checkpoints. It drives a World; it knows nothing of SIMD or of the kernels' insides.
#include <atomic>
#include <string>

#include "run.hpp"
#include "scene.hpp"

namespace silo {

struct SiloOptions {
  std::uint64_t checkpoint_every = 0;  // steps between checkpoints (0: none but on signals)
  std::string save_packing;            // write the settled packing here
  std::string from_packing;            // start from this settled packing (skip fill, settle)
  std::string resume_dir;              // continue the run whose checkpoint is in this folder
  std::uint64_t interrupt_at_step = 0; // testing: behave as if a signal arrived at this step
  const std::atomic<bool>* stop = nullptr;
  bool progress_tty = false; // progress on stderr as one updating line
  bool quiet = false;        // no progress lines at all
};

// Runs the silo scene; outputs go to scene.out_dir (traj.bin, log.csv, summary.json,
// checkpoint.bin). With options.resume_dir the scene comes from the checkpoint.
RunResult run_silo(const Scene& scene, const SiloOptions& options);

// The scene stored in a checkpoint or packing file. Throws SceneError.
Scene scene_of_state_file(const std::string& path);

} // namespace silo
