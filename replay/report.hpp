#pragma once
// Writing what the analysis found: replay.json, one CSV per table or curve, gnuplot scripts
// beside them and the SVG plots they draw, the headline table; and the sweep over runs.
#include <filesystem>
#include <string>
#include <vector>

#include "analysis.hpp"

namespace silo {

// CSV with the shortest round-trip decimal of every number.
void write_csv(const std::filesystem::path& p, const Curve& c);

// Writes name.gp (the script, reading CSVs in the same folder) for name.svg.
void write_plot(const std::filesystem::path& dir, const std::string& name, const std::string& body);
// Runs gnuplot on every script written; false (and a warning) when gnuplot is missing.
bool draw_plots(const std::filesystem::path& dir, const std::vector<std::string>& names);

// Everything of one run. Returns the plots' names.
std::vector<std::string> write_run(const Results& r, const std::string& trajectory,
                                   const std::filesystem::path& dir);
void print_headline(const Results& r, const std::string& trajectory);

// The sweep: one row per run and the fits across runs, grouped by friction.
void write_sweep(const std::vector<Results>& runs, const std::vector<std::string>& paths,
                 const std::filesystem::path& dir, bool plots);

} // namespace silo

namespace silo {
// Pictures of the whole silo and of the outlet region coloured by net contact force, speed
// and angular velocity, from the recorded frames nearest `step`.
void write_snapshot(TrajectoryReader& in, std::uint64_t step, const std::filesystem::path& dir,
                    bool plots);
} // namespace silo
