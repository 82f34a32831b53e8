// mrnav scanner-emulator: the simulated scanner of a scenario's world
// behind the OpenIGTLink scanner protocol (control/igtl_protocol.hpp): it images
// with the fast model, plays the received propulsion, and publishes the ground
// truth on its own device name ("GroundTruth") for testing, and images the scan
// planes a client sets (TRANSFORM PLANE_0..2, Cartesian planes only). Binds 127.0.0.1
// unless --bind says otherwise; faults can be injected for the tests.

#include <cstdio>
#include <fstream>
#include <iostream>

#include "control/frame_allocator.hpp"
#include "control/igtl_scanner_server.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "tools/commands.hpp"
#include "tools/navigation_run.hpp"
#include "tools/scenario.hpp"
#include "tools/stop_signal.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct EmulatorOptions {
  fs::path scenario;
  int port = 18944;
  std::string bind = "127.0.0.1";
  fs::path port_file;
  bool forever = false;
  double max_body_mib = 64.0;
  double idle_timeout_s = 60.0;
  control::igtl::ServerFaults faults;
  double stall_ms = 500.0;
};

json::Json summary_of(sim::SimulatedScanner& scanner) {
  json::Json history = json::Json::array();
  for (const auto& [t, positions] : scanner.history()) {
    json::Json p = json::Json::array();
    for (const Eigen::Vector3d& v : positions) p.push_back({v.x(), v.y(), v.z()});
    history.push_back({{"t_s", t}, {"p_m", p}});
  }
  return {{"history", history},
          {"collisions", scanner.dynamics().collisions()},
          {"imaging_wall_s", scanner.imaging_wall_s()},
          {"dynamics_wall_s", scanner.dynamics_wall_s()}};
}

int run_emulator(const EmulatorOptions& o) {
  if (o.port < 0 || o.port > 65535) throw Error(ErrorCode::kInvalidInput, "--port: outside 0..65535");
  if (!(o.max_body_mib > 0.0 && o.max_body_mib <= 4096.0)) throw Error(ErrorCode::kInvalidInput, "--max-message-mib: outside (0, 4096]");
  if (o.bind != "127.0.0.1" && o.bind != "localhost" && o.bind != "::1")
    std::fprintf(stderr, "scanner-emulator: warning: binding %s: anyone who can reach it can steer the (simulated) scanner\n", o.bind.c_str());
  control::keep_frame_buffers_on_heap();  // frames reuse heap pages instead of faulting in fresh ones
  const Scenario s = o.scenario.empty() ? default_scenario() : read_scenario_file(o.scenario);
  const std::unique_ptr<sim::SimulatedScanner> scanner = make_simulated_scanner(s);
  control::igtl::ScannerServerOptions so;
  so.bind_host = o.bind;
  so.port = o.port;
  so.once = !o.forever;
  so.idle_timeout_s = o.idle_timeout_s;
  so.limits.max_body_bytes = static_cast<std::uint64_t>(o.max_body_mib * 1024 * 1024);
  so.faults = o.faults;
  so.faults.stall_s = o.stall_ms * 1e-3;
  control::igtl::ScannerServer server(*scanner, s.navigator.imaging, so, [&] { return scanner->truth_at_last_k_center(); },
                                      [&] { return summary_of(*scanner); }, [&] { return scanner->truth_at_last_projection(); });
  std::printf("scanner-emulator %s: listening on %s:%d\n", s.name.c_str(), o.bind.c_str(), server.port());
  std::fflush(stdout);
  if (!o.port_file.empty()) {  // written whole under a temporary name: a reader never sees half a number
    const fs::path tmp = o.port_file.string() + ".tmp";
    std::ofstream(tmp) << server.port() << "\n";
    fs::rename(tmp, o.port_file);
  }
  catch_stop_signals();  // SIGTERM/SIGINT: the server stops within 0.2 s and the summary is printed
  server.serve([] { return stop_signal() == 0; });
  restore_stop_signals();
  if (stop_signal() != 0) std::printf("scanner-emulator: stopped by %s\n", stop_signal_name());
  std::printf("scanner-emulator: session ended at t %.2f s\n", scanner->time_s());
  for (const auto& [what, n] : server.received())
    if (what.rfind("TRANSFORM PLANE_", 0) == 0) std::printf("  received %zu: %s\n", n, what.c_str());
  for (const auto& [what, n] : server.dropped()) std::printf("  dropped %zu: %s\n", n, what.c_str());
  if (server.silent_closed() > 0) std::printf("  closed %zu connection(s) that never spoke\n", server.silent_closed());
  return 0;
}

}  // namespace

void add_scanner_emulator_command(CLI::App& app) {
  auto o = std::make_shared<EmulatorOptions>();
  CLI::App* cmd = app.add_subcommand("scanner-emulator", "a simulated scanner over OpenIGTLink (the scenario's world imaged with the fast "
                                                         "model, received propulsion applied, ground truth on device GroundTruth)");
  cmd->add_option("scenario,--scenario", o->scenario, "scenario JSON (default: the thesis parcours)");
  cmd->add_option("--port", o->port, "TCP port (0: any free port, printed and written to --port-file)")->default_val(18944);
  cmd->add_option("--bind", o->bind, "address to listen on (default 127.0.0.1; anything else is reachable by others: warned)");
  cmd->add_option("--port-file", o->port_file, "write the port listened on into this file once listening");
  cmd->add_flag("--serve-forever", o->forever, "keep serving after a client's STOP");
  cmd->add_option("--max-message-mib", o->max_body_mib, "largest message body accepted")->default_val(64.0);
  cmd->add_option("--idle-timeout-s", o->idle_timeout_s, "drop a client silent this long")->default_val(60.0);
  cmd->add_option("--fault-disconnect-at-s", o->faults.disconnect_at_s, "test fault: drop the link at this scanner time");
  cmd->add_option("--fault-disconnect-s", o->faults.disconnect_for_s, "test fault: nobody can connect for this many wall seconds")->default_val(1.0);
  cmd->add_option("--fault-stall-at-s", o->faults.stall_at_s, "test fault: deliver the first frame after this scanner time late");
  cmd->add_option("--fault-stall-ms", o->stall_ms, "test fault: by this much")->default_val(500.0);
  cmd->add_option("--fault-drop-every", o->faults.drop_every, "test fault: every n-th frame is acquired but never delivered");
  cmd->callback([o] {
    if (const int rc = run_emulator(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
