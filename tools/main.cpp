// mrnav: one binary, one subcommand per job (ARCHITECTURE.md).
// Exit status: 0 ok, 1 runtime failure, 2 bad input or usage.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <opencv2/core/utils/logger.hpp>

#include "core/error.hpp"
#include "core/single_line.hpp"
#include "core/log.hpp"
#include "core/progress.hpp"
#include "tools/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mrnav: MRI closed-loop navigation and simulation for magnetic capsules and particles", "mrnav"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("mrnav ") + MRNAV_VERSION);
  // -v after the subcommand too ("mrnav scan -v ..."): its unknown options fall through to here.
  app.fallthrough();
  int verbosity = 0;
  app.add_flag("-v,--verbose", verbosity, "more log output on stderr (-v info, -vv debug)");
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress on stderr, before or after the command");
  // OpenCV's decoders log their own complaints about a bad image on stderr ("[ERROR:0@0.006] ...
  // OpenJPEG2000: JP2H box missing", "imread_(...): can't read header"); mrnav says what was wrong
  // itself, in one line (issue 25). With -vv they are shown, for debugging.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  app.parse_complete_callback([&] {
    if (quiet) mrnav::Progress::silence();
    if (verbosity >= 2) {
      mrnav::log::set_level(mrnav::log::Level::kDebug);
      cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_WARNING);
    } else if (verbosity == 1) {
      mrnav::log::set_level(mrnav::log::Level::kInfo);
    }
  });
  mrnav::tools::add_dicom_command(app);
  mrnav::tools::add_demo_command(app);
  mrnav::tools::add_scan_command(app);
  mrnav::tools::add_register_command(app);
  mrnav::tools::add_register_learn_gloh_command(app);
  mrnav::tools::add_register_study_command(app);
  mrnav::tools::add_localize_command(app);
  mrnav::tools::add_classify_command(app);
  mrnav::tools::add_train_command(app);
  mrnav::tools::add_simulate_command(app);
  mrnav::tools::add_scanner_emulator_command(app);
  mrnav::tools::add_navigate_command(app);
  mrnav::tools::add_dicom_receive_command(app);
  mrnav::tools::add_sweep_command(app);
  if (argc == 1) {  // no command: show what there is
    std::cerr << app.help();
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own non-zero status, already reported
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // help exits 0; a usage error prints the message and exits 2
  } catch (const mrnav::Error& e) {
    std::cerr << "mrnav: error: " << mrnav::single_line(e.what()) << "\n";  // one line, whatever the input held
    return mrnav::exit_status(e.code());
  } catch (const std::exception& e) {
    std::cerr << "mrnav: error: " << mrnav::single_line(e.what()) << "\n";
    return 1;
  }
  return 0;
}
