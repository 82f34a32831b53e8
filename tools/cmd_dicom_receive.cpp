// mrnav dicom-receive: a DICOM storage SCP. Received instances land
// atomically in OUT/<study>/<series>/<sop>.dcm; each complete series is handed on:
// OUT/<study>/<series>/series.json (what arrived, how mrnav reads it) and, with
// --localize, the capsule localisation of every readable volume in it.

#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "control/dicom_receiver.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/dicom_series.hpp"
#include "tools/commands.hpp"
#include "tools/series_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct ReceiveOptions {
  control::DicomReceiverOptions receiver;
  fs::path port_file;
  bool localize = false;
};

control::DicomReceiver* g_receiver = nullptr;  // for the signal handler: stop between associations
extern "C" void stop_receiving(int) {
  if (g_receiver) g_receiver->stop();
}

// Written under a temporary name and renamed: a reader never sees half a file.
void write_whole(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".part");
  {
    std::ofstream out(tmp, std::ios::binary);
    out << content;
    if (!out.flush()) throw Error(ErrorCode::kUnavailable, "dicom-receive: cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

json::Json instance_json(const control::ReceivedInstance& i) {
  return {{"sop_instance_uid", i.sop_instance_uid}, {"sop_class_uid", i.sop_class_uid},
          {"transfer_syntax_uid", i.transfer_syntax_uid}, {"file", i.file.filename().string()},
          {"instance_number", i.instance_number}, {"frames", i.frames},
          {"acquisition_datetime", i.acquisition_datetime}, {"arrival_s", i.arrival_s}};
}

void hand_on(const control::ReceivedSeries& s, bool localize, const mri::CapsuleLocalizer* localizer) {
  json::Json out = {{"study_instance_uid", s.study_uid}, {"series_instance_uid", s.series_uid}, {"series_number", s.series_number},
                    {"modality", s.modality},          {"series_description", s.description}, {"calling_ae", s.calling_ae},
                    {"completed_by", s.completed_by}};
  json::Json instances = json::Json::array();
  for (const auto& i : s.instances) instances.push_back(instance_json(i));
  out["instances"] = instances;
  // How mrnav reads what arrived (the series may split by echo or orientation, or be refused).
  json::Json volumes = json::Json::array();
  const mri::DicomScan scan = mri::scan_dicom(s.folder);
  std::size_t localized = 0;
  for (const auto& v : scan.series) {
    json::Json j = series_json(v);
    if (localize && v.readable()) {
      try {
        j["localization"] = mri::detections_json(localizer->localize(mri::read_volume(v)));
        ++localized;
      } catch (const Error& e) {
        j["localization_error"] = e.what();
      }
    }
    volumes.push_back(j);
  }
  out["volumes"] = volumes;
  write_whole(s.folder / "series.json", out.dump(2, ' ', false, json::Json::error_handler_t::replace) + "\n");  // a path may not be UTF-8
  std::printf("series %s: %zu instance(s), %s; %zu volume(s)%s -> %s\n", s.series_uid.c_str(), s.instances.size(), s.completed_by.c_str(),
              scan.series.size(), localize ? (", " + std::to_string(localized) + " localised").c_str() : "", s.folder.string().c_str());
  std::fflush(stdout);
}

int run_receive(ReceiveOptions o) {
  control::DicomReceiverOptions& r = o.receiver;
  if (r.out_dir.empty()) r.out_dir = "mrnav-dicom-receive";  // every command's default: mrnav-<command>
  if (r.bind_host != "127.0.0.1" && r.bind_host != "localhost" && r.bind_host != "::1")
    std::fprintf(stderr, "dicom-receive: warning: binding %s: anyone who can reach it can store files into %s\n", r.bind_host.c_str(),
                 r.out_dir.string().c_str());
  std::unique_ptr<mri::CapsuleLocalizer> localizer;
  if (o.localize) localizer = std::make_unique<mri::CapsuleLocalizer>(mri::CapsuleLocalizer::with_default_model());
  control::DicomReceiver receiver(r, [&](const control::ReceivedSeries& s) { hand_on(s, o.localize, localizer.get()); });
  std::printf("dicom-receive: AE %s listening on %s:%d, storing into %s\n", r.ae_title.c_str(), r.bind_host.c_str(), receiver.port(),
              r.out_dir.string().c_str());
  std::fflush(stdout);
  if (!o.port_file.empty()) {
    const fs::path tmp = o.port_file.string() + ".tmp";
    std::ofstream(tmp) << receiver.port() << "\n";
    fs::rename(tmp, o.port_file);
  }
  g_receiver = &receiver;
  std::signal(SIGINT, stop_receiving);
  std::signal(SIGTERM, stop_receiving);
  receiver.serve();
  g_receiver = nullptr;
  const control::DicomReceiverStats st = receiver.stats();
  std::printf("dicom-receive: %zu association(s) (%zu refused), %zu instance(s) stored, %zu refused, %zu series handed on, %zu silent "
              "connection(s) closed\n",
              st.associations, st.associations_refused, st.stored, st.rejected, st.series_handed_on, st.silent_closed);
  return 0;
}

}  // namespace

void add_dicom_receive_command(CLI::App& app) {
  auto o = std::make_shared<ReceiveOptions>();
  CLI::App* cmd = app.add_subcommand("dicom-receive", "a DICOM storage receiver (C-STORE SCP): instances into OUT/<study>/<series>/, "
                                                      "each complete series described in series.json (and localised with --localize)");
  cmd->add_option("--port", o->receiver.port, "TCP port (0: any free port, printed and written to --port-file)")->default_val(11112);
  cmd->add_option("--aet", o->receiver.ae_title, "the AE title SCUs must call")->default_val("MRNAV");
  cmd->add_option("--out", o->receiver.out_dir, "folder to store into (made if its parent exists; default: mrnav-dicom-receive)");
  cmd->add_option("--bind", o->receiver.bind_host, "address to listen on (default 127.0.0.1; anything else is reachable by others: warned)");
  cmd->add_option("--port-file", o->port_file, "write the port listened on into this file once listening");
  cmd->add_option("--max-associations", o->receiver.max_associations, "exit after this many associations (default 0: until SIGINT/SIGTERM)")
      ->default_val(0);
  cmd->add_option("--timeout-s", o->receiver.timeout_s, "drop a peer silent this long within an association")->default_val(30.0);
  cmd->add_flag("--localize", o->localize, "run `mrnav localize` (the built-in capsule model) on every readable volume of a complete series");
  cmd->callback([o] {
    if (const int rc = run_receive(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
