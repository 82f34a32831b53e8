#pragma once
// Each tools/cmd_<name>.cpp adds one `mrnav <name>` subcommand: it parses
// flags into an options struct and calls library functions.

#include <CLI/CLI.hpp>

namespace mrnav::tools {

void add_dicom_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_scan_command(CLI::App& app);
void add_register_command(CLI::App& app);
void add_localize_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_scanner_emulator_command(CLI::App& app);
void add_navigate_command(CLI::App& app);
void add_register_learn_gloh_command(CLI::App& app);
void add_register_study_command(CLI::App& app);
void add_classify_command(CLI::App& app);
void add_dicom_receive_command(CLI::App& app);
void add_sweep_command(CLI::App& app);

}  // namespace mrnav::tools
