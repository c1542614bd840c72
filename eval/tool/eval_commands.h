// The subcommands of dome-eval, one source file each: add<Name>Command
// registers the subcommand, its options and its callback on the app.
#pragma once
#include <CLI/CLI.hpp>

namespace dome::eval {

void addGeomCommand(CLI::App& app);   // geom_command.cpp: mesh against ground-truth mesh
void addImageCommand(CLI::App& app);  // image_command.cpp: image against reference image
void addSynthCommand(CLI::App& app);  // synth_command.cpp: synthetic dome capture with ground truth
void addReportCommand(CLI::App& app); // report_command.cpp: HTML report of a run folder
void addBtfCommand(CLI::App& app);    // btf_command.cpp: per-stage BTF error against the ground-truth BTF

}  // namespace dome::eval
