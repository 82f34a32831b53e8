// mrnav sweep: many navigation runs of one scenario along the axes of a sweep
// file (docs/sweep.md), on -j worker processes or on MPI ranks, resumable; the
// outputs summarise every point.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/staged_output.hpp"
#include "runs/mpi_pool.hpp"
#include "runs/process_pool.hpp"
#include "runs/sweep_plan.hpp"
#include "tools/commands.hpp"
#include "tools/navigation_report.hpp"
#include "tools/navigation_run.hpp"
#include "tools/scenario.hpp"
#include "tools/sweep_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct SweepOptions {
  fs::path sweep;
  fs::path out;
  int jobs = 1;
  std::string keep = "records";  // "frames": every output simulate writes, per run
  bool quiet = false;
};

fs::path run_record(const fs::path& out, std::size_t index) { return out / "runs" / sweep_run_name(index) / "run.json"; }

void write_file(const fs::path& file, const std::string& text) {
  StagedPath staged(file, StagedPath::Kind::kFile);
  std::ofstream f(staged.staging(), std::ios::binary);
  f << text;
  if (!f.flush()) throw Error(ErrorCode::kUnavailable, file.string() + ": write failed");
  f.close();
  staged.commit();
}

// The base scenario a sweep names: a built-in one, or a file beside the sweep.
json::Json base_scenario(const std::string& name, const fs::path& sweep_file) {
  if (name == "parcours") return json::parse_text(default_scenario_text(), "parcours (built in)");
  const fs::path file = fs::path(name).is_absolute() ? fs::path(name) : sweep_file.parent_path() / name;
  if (!fs::is_regular_file(file))
    throw Error(ErrorCode::kInvalidInput, sweep_file.string() + ".scenario: \"" + name +
                                              "\" is neither a built-in scenario (parcours) nor a file (looked for " + file.string() + ")");
  return json::parse_file(file);
}

// Every run's scenario is read as `simulate` would read it, before any runs.
runs::SweepPlan read_plan(const fs::path& sweep_file) {
  const std::string where = sweep_file.string();
  const json::Json sweep = json::parse_file(sweep_file);
  const json::Json base = base_scenario(runs::sweep_scenario_name(sweep, where), sweep_file);
  runs::SweepPlan plan = runs::plan_sweep(sweep, where, base, {"/scanner/seed", ScannerSettings{}.seed});
  for (const runs::SweepRun& r : plan.runs)
    read_scenario(plan.scenario_of(r), where + ": run " + std::to_string(r.index) + " (" + runs::describe_parameters(r.parameters) + "): scenario");
  return plan;
}

// The output folder, new or the same sweep's (resumed); the runs not yet recorded.
std::vector<std::size_t> prepare_folder(const runs::SweepPlan& plan, const fs::path& out) {
  const json::Json identity = plan.identity();
  const fs::path plan_file = out / "plan.json";
  if (fs::exists(plan_file)) {
    if (json::parse_file(plan_file) != identity)
      throw Error(ErrorCode::kInvalidInput, out.string() + " holds another sweep (its plan.json lists other runs): choose another "
                                                           "--out, or remove it to start again");
  } else if (fs::exists(out) && !fs::is_empty(out)) {
    throw Error(ErrorCode::kInvalidInput, out.string() + " exists and is not a sweep's folder (no plan.json): choose another --out");
  } else {
    fs::create_directories(out);
    write_file(plan_file, identity.dump(1) + "\n");
  }
  fs::create_directories(out / "runs");
  std::vector<std::size_t> pending;
  for (const runs::SweepRun& r : plan.runs)
    if (!fs::exists(run_record(out, r.index))) pending.push_back(r.index);
  return pending;
}

// One run, recorded whatever happens to it: its outputs, or run.json with its error.
void run_one(const runs::SweepPlan& plan, std::size_t index, const fs::path& out, bool keep_frames) {
  const runs::SweepRun& run = plan.runs[index];
  json::Json parameters = json::Json::object();
  for (const auto& [key, value] : run.parameters) parameters[key] = value;
  const json::Json sweep = {{"run", run.index}, {"point", run.point}, {"repeat", run.repeat}, {"seed", run.seed}, {"parameters", parameters}};
  StagedPath staged(out / "runs" / sweep_run_name(index), StagedPath::Kind::kDirectory);
  std::string error;
  try {
    Scenario s = read_scenario(plan.scenario_of(run), "run " + std::to_string(index));
    if (!keep_frames) s.outputs.frames = s.outputs.dicom = false;
    const NavigationResult result = run_navigation(s, s.outputs.frames || s.outputs.dicom);
    const json::Json metrics = navigation_metrics(s, result);
    if (keep_frames) {
      write_navigation_outputs(s, result, metrics, staged.staging(), {{"sweep", sweep}});
    } else {
      json::Json record = navigation_record(s, result, metrics);
      record["sweep"] = sweep;
      write_navigation_record(s, result, record, staged.staging());
    }
  } catch (const Error& e) {
    error = e.what();
  } catch (const std::exception&) {  // a dependency's text is not the user's message
    error = "internal error";
  }
  if (!error.empty()) {
    fs::remove_all(staged.staging());
    fs::create_directories(staged.staging());
    std::ofstream(staged.staging() / "run.json") << json::Json{{"sweep", sweep}, {"error", error}}.dump(2) << "\n";
  }
  staged.commit();
}

// "sweep: 5/12 runs, 0.41 runs/s, about 17 s left": on a terminal rewritten in place.
class Progress {
 public:
  Progress(bool quiet, std::size_t before, std::size_t total) : quiet_(quiet), before_(before), total_(total) {}
  void operator()(std::size_t done, std::size_t) {
    if (quiet_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double rate = s > 0 ? static_cast<double>(done) / s : 0.0;
    const std::size_t left = total_ - before_ - done;
    if (!tty_ && done == shown_) return;
    shown_ = done;
    std::fprintf(stderr, "%ssweep: %zu/%zu runs, %.2f runs/s", tty_ ? "\r" : "", before_ + done, total_, rate);
    if (rate > 0 && left > 0) std::fprintf(stderr, ", about %.0f s left", static_cast<double>(left) / rate);
    std::fprintf(stderr, "%s", tty_ ? "   " : "\n");
  }
  ~Progress() {
    if (tty_ && !quiet_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_, tty_ = isatty(STDERR_FILENO) != 0;
  std::size_t before_, total_, shown_ = static_cast<std::size_t>(-1);
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// After the runs: every record read back, the summaries written; missing runs are an error that
// a rerun mends.
void summarise(const runs::SweepPlan& plan, const fs::path& out, const runs::PoolReport& report) {
  std::vector<SweepRow> rows(plan.runs.size());
  std::vector<std::size_t> missing;
  for (const runs::SweepRun& r : plan.runs) {
    const fs::path file = run_record(out, r.index);
    if (!fs::exists(file)) {
      missing.push_back(r.index);
      continue;
    }
    rows[r.index] = sweep_row(json::parse_file(file));
  }
  for (const std::string& lost : report.lost) std::fprintf(stderr, "sweep: %s\n", lost.c_str());
  if (!missing.empty())
    throw Error(ErrorCode::kUnavailable, std::to_string(missing.size()) + " of " + std::to_string(plan.runs.size()) + " runs have no record (run " +
                                             std::to_string(missing.front()) + " first): the same command resumes the sweep");
  const json::Json summary = sweep_json(plan, rows);
  write_file(out / "sweep.csv", sweep_csv(plan, rows));
  write_file(out / "sweep.json", summary.dump(1) + "\n");
  write_sweep_png(plan, rows, out / "sweep.png");
  write_file(out / "report.html", sweep_report_html(plan, summary));
  std::printf("sweep of %s: %zu runs (%zu points x %zu repeats), %zu completed, %zu failed; wrote %s/{plan.json,runs/,sweep.csv,"
              "sweep.json,sweep.png,report.html}\n",
              plan.scenario.c_str(), plan.runs.size(), plan.points, plan.repeats, summary.at("completed").get<std::size_t>(),
              summary.at("failed").get<std::size_t>(), out.string().c_str());
}

int run_sweep(const SweepOptions& given) {
  SweepOptions o = given;
  o.quiet = o.quiet || mrnav::Progress::silenced();  // `mrnav -q sweep` as `mrnav sweep -q`
  std::unique_ptr<runs::MpiWorld> mpi;
  if (runs::launched_by_mpi()) mpi = std::make_unique<runs::MpiWorld>();
  const bool root = !mpi || mpi->rank() == 0;
  const runs::SweepPlan plan = read_plan(o.sweep);  // on every rank: each reads the same files

  std::vector<std::size_t> pending;
  if (root) {
    try {
      pending = prepare_folder(plan, o.out);
    } catch (...) {
      if (mpi) mpi->broadcast(2);  // the other ranks stop with rank 0
      throw;
    }
  }
  if (mpi) {
    if (const int status = mpi->broadcast(0); status != 0) return status;
    pending = mpi->broadcast(pending);
  }
  if (root && !o.quiet)
    std::fprintf(stderr, "sweep of %s: %zu runs, %zu to run, on %d %s\n", plan.scenario.c_str(), plan.runs.size(), pending.size(),
                 mpi ? mpi->size() : o.jobs, mpi ? "MPI ranks" : o.jobs == 1 ? "process" : "worker processes");

  const bool keep_frames = o.keep == "frames";
  const auto job = [&](std::size_t index) { run_one(plan, index, o.out, keep_frames); };
  runs::PoolReport report;
  {
    Progress progress(o.quiet || !root, plan.runs.size() - pending.size(), plan.runs.size());
    const auto show = [&](std::size_t done, std::size_t total) { progress(done, total); };
    report = mpi ? runs::run_mpi_pool(*mpi, pending, job, show) : runs::run_process_pool(pending, o.jobs, job, show);
  }
  if (root) summarise(plan, o.out, report);
  return 0;
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand("sweep", "many navigation runs of one scenario along the keys of a sweep file (grid, random "
                                              "draws, repeats), on worker processes or MPI ranks; resumable (docs/sweep.md)");
  cmd->footer("Under mpirun (mpirun -np N mrnav sweep ...) rank 0 hands the runs out and runs some itself; every rank "
              "writes its runs into --out, which must be shared between hosts.\nExit status: 0 every run recorded and "
              "summarised (a run that fails or does not complete is a row, not an error); 2 bad input (nothing run); "
              "1 runs are missing (a worker died): the same command resumes.");
  cmd->add_option("sweep", o->sweep, "SWEEP.json (docs/sweep.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "output folder: plan.json, runs/NNNNN/, sweep.csv, sweep.json, sweep.png, report.html")->required();
  cmd->add_option("-j,--jobs", o->jobs, "worker processes on this machine (ignored under mpirun)")->check(CLI::Range(1, 256));
  cmd->add_option("--keep", o->keep, "what each run writes: records (run.json, trajectory.csv) or frames (everything simulate writes)")
      ->check(CLI::IsMember({"records", "frames"}));
  cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
  cmd->callback([o] {
    if (const int rc = run_sweep(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
