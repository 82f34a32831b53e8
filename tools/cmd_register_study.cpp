// mrnav register-study PAIRS.json --out DIR: the detector-combination selection
// of thesis 5.2.2 and the ch. 7 evaluation on the user's own image pairs; writes
// study.json, profile.json (for `mrnav register --profile`) and the plots of
// thesis figs. 7.8, 7.9/7.10, 7.17-7.23 and 7.24. Exit 2 for bad input, nothing written.
//
// PAIRS.json:
//   {"profile": "NAME",                       // the profile's name
//    "pairs": [{"name": "dvd-1", "base": "sem.tif", "target": "afm.gwy",   // relative to PAIRS.json
//               "T_base_target": [[a, b, c], [d, e, f], [g, h, i]]}      // the truth, or:
//              {"name": ..., "base": ..., "target": ...,
//               "landmarks_base_px": [[x, y], ...], "landmarks_target_px": [[x, y], ...],
//               "landmark_model": "affine"},   // the truth fitted to the landmarks
//              {"synthetic": {"count": 5, "seed": 1, "size_px": 400}}],  // thesis 7.2.3 pairs
//    optional: "detectors": [...], "descriptor": "sift", "descriptors": [...],
//    "min_features_per_mpx": 10, "max_features_per_mpx": 20000, "seed": 1, "level_afm": true,
//    per pair "base_pixel_nm", "target_pixel_nm", "base_channel", "target_channel"}

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>

#include "core/error.hpp"
#include "core/json.hpp"
#include "core/staged_output.hpp"
#include "core/text.hpp"
#include "register/pipeline.hpp"
#include "register/scan_reader.hpp"
#include "register/study.hpp"
#include "register/transform_model.hpp"
#include "tools/commands.hpp"
#include "tools/plot.hpp"
#include "tools/register_profile.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct StudyCliOptions {
  fs::path pairs, out;
  int threads = 0;
  bool install = false;
};

struct StudyInput {
  std::string profile;
  std::vector<reg::StudyPair> pairs;
  reg::StudyOptions options;
};

Eigen::Matrix3d matrix3(const json::Json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw Error(ErrorCode::kInvalidInput, where + ": expected a 3x3 matrix");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    if (!j[static_cast<std::size_t>(r)].is_array() || j[static_cast<std::size_t>(r)].size() != 3)
      throw Error(ErrorCode::kInvalidInput, where + ": expected a 3x3 matrix");
    for (int c = 0; c < 3; ++c) m(r, c) = j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  }
  if (!(std::abs(m.determinant()) > 1e-12)) throw Error(ErrorCode::kInvalidInput, where + ": singular transform");
  return m;
}

reg::Points points(const std::vector<std::vector<double>>& v, const std::string& where) {
  reg::Points p;
  for (const auto& x : v) {
    if (x.size() != 2) throw Error(ErrorCode::kInvalidInput, where + ": each landmark is [x, y]");
    p.emplace_back(x[0], x[1]);
  }
  return p;
}

StudyInput read_input(const fs::path& file) {
  const json::Json j = json::parse_file(file);
  json::ObjectReader r(j, file.string());
  StudyInput in;
  in.profile = r.required<std::string>("profile");
  r.optional("detectors", in.options.detectors);
  r.optional("descriptor", in.options.descriptor);
  r.optional("descriptors", in.options.descriptors);
  r.optional("min_features_per_mpx", in.options.min_features_per_mpx);
  r.optional("max_features_per_mpx", in.options.max_features_per_mpx);
  r.optional("seed", in.options.seed);
  bool level_afm = true;
  r.optional("level_afm", level_afm);
  const json::Json& list = r.child("pairs");
  r.finish();
  if (!list.is_array() || list.empty()) throw Error(ErrorCode::kInvalidInput, file.string() + ": pairs: expected a non-empty array");
  if (!(in.options.min_features_per_mpx >= 0 && in.options.max_features_per_mpx > in.options.min_features_per_mpx))
    throw Error(ErrorCode::kInvalidInput, file.string() + ": need 0 <= min_features_per_mpx < max_features_per_mpx");
  const fs::path dir = file.parent_path();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = file.string() + ": pairs[" + std::to_string(i) + "]";
    json::ObjectReader p(list[i], where);
    if (p.has("synthetic")) {
      json::ObjectReader s(p.child("synthetic"), where + ".synthetic");
      int count = 5, size_px = 400;
      unsigned seed = 1;
      s.optional("count", count);
      s.optional("seed", seed);
      s.optional("size_px", size_px);
      s.finish();
      p.finish();
      if (count < 1 || count > 100 || size_px < 64 || size_px > 4096)
        throw Error(ErrorCode::kInvalidInput, where + ".synthetic: count in 1..100, size_px in 64..4096");
      for (auto& sp : reg::synthetic_study_pairs(count, seed, size_px)) in.pairs.push_back(std::move(sp));
      continue;
    }
    reg::StudyPair sp;
    sp.name = p.required<std::string>("name");
    const fs::path base = dir / p.required<std::string>("base"), target = dir / p.required<std::string>("target");
    double base_nm = 0, target_nm = 0;
    std::string base_channel, target_channel;
    p.optional("base_pixel_nm", base_nm);
    p.optional("target_pixel_nm", target_nm);
    p.optional("base_channel", base_channel);
    p.optional("target_channel", target_channel);
    if (p.has("T_base_target")) {
      sp.T_base_target = matrix3(p.child("T_base_target"), where + ".T_base_target");
    } else {
      const auto lb = points(p.required<std::vector<std::vector<double>>>("landmarks_base_px"), where + ".landmarks_base_px");
      const auto lt = points(p.required<std::vector<std::vector<double>>>("landmarks_target_px"), where + ".landmarks_target_px");
      std::string model = "affine";
      p.optional("landmark_model", model);
      if (lb.size() != lt.size()) throw Error(ErrorCode::kInvalidInput, where + ": landmark lists differ in length");
      const auto T = reg::fit_model(reg::parse_model(model), lt, lb);
      if (!T) throw Error(ErrorCode::kInvalidInput, where + ": the landmarks fix no " + model + " transform (too few or collinear)");
      sp.T_base_target = *T;
    }
    p.finish();
    constexpr double kNmToM = 1e-9;
    const reg::Scan b = reg::read_scan(base, {.pixel_size_m = base_nm * kNmToM, .channel = base_channel});
    const reg::Scan t = reg::read_scan(target, {.pixel_size_m = target_nm * kNmToM, .channel = target_channel});
    sp.base_f32 = reg::levelled_values(b, level_afm);
    sp.target_f32 = reg::levelled_values(t, level_afm);
    in.pairs.push_back(std::move(sp));
  }
  return in;
}

// JSON has no infinity: a failed registration's e_rms is null.
json::Json finite_or_null(double v) { return std::isfinite(v) ? json::Json(v) : json::Json(nullptr); }

json::Json study_json(const reg::StudyResult& r) {
  json::Json j;
  j["pairs"] = r.pair_names;
  for (const auto& d : r.detectors)
    j["detectors"].push_back({{"name", d.name}, {"repeatability", d.repeatability}, {"features_per_mpx", d.features_per_mpx},
                              {"mean_repeatability", d.mean_repeatability}, {"mean_features_per_mpx", d.mean_features_per_mpx}, {"kept", d.kept}});
  j["ranking"] = r.ranking;
  for (const auto& c : r.combinations) {
    json::Json x = {{"detectors", c.detectors}, {"inter_repeatability", c.inter_repeatability}, {"rank_score", c.rank_score}};
    if (c.matched) {
      x["matching_score"] = c.matching_score;
      x["correct_matches"] = c.correct_matches;
      x["mean_matching_score"] = c.mean_matching_score;
      x["total_correct"] = c.total_correct;
    }
    j["combinations"].push_back(x);
  }
  j["chosen"] = r.chosen;
  j["descriptor"] = r.descriptor;
  for (const auto& d : r.descriptors)
    j["descriptors"].push_back({{"name", d.name}, {"matching_score", d.matching_score}, {"correct_matches", d.correct_matches},
                                {"mean_matching_score", d.mean_matching_score}, {"total_correct", d.total_correct}});
  for (const auto& c : r.recall) {
    json::Json pts = json::Json::array();
    for (const auto& p : c.points) pts.push_back({{"ratio", p.ratio_threshold}, {"recall", p.recall}, {"one_minus_precision", p.one_minus_precision}});
    j["recall_precision"].push_back({{"label", c.label}, {"points", pts}});
  }
  auto list = [](const std::vector<double>& v) {
    json::Json a = json::Json::array();
    for (double x : v) a.push_back(finite_or_null(x));
    return a;
  };
  j["e_rms_px"] = {{"features", list(r.erms.feature)}, {"mi", list(r.erms.mi)}, {"nmi", list(r.erms.nmi)}, {"cc", list(r.erms.cc)}};
  return j;
}

const PlotColour kColours[] = {PlotColour::kBlue, PlotColour::kRed, PlotColour::kGreen, PlotColour::kOrange,
                               PlotColour::kPurple, PlotColour::kBlack, PlotColour::kGrey};
PlotColour colour(std::size_t i) { return kColours[i % (sizeof(kColours) / sizeof(kColours[0]))]; }

std::vector<double> indices(std::size_t n) {
  std::vector<double> x;
  for (std::size_t i = 0; i < n; ++i) x.push_back(static_cast<double>(i + 1));
  return x;
}

// Fig. 7.8: repeatability per detector (lines) over the pairs.
Plot repeatability_plot(const reg::StudyResult& r) {
  PlotPanel p{"Inter-modal repeatability per detector (thesis fig. 7.8)", "pair", "repeatability", 0.5, r.pair_names.size() + 0.5, 0, 1, false, {}, {}};
  for (std::size_t k = 0; k < r.detectors.size(); ++k)
    p.series.push_back({r.detectors[k].name + (r.detectors[k].kept ? "" : " (dropped)"), indices(r.pair_names.size()), r.detectors[k].repeatability,
                        colour(k), true, !r.detectors[k].kept, 1.2});
  return {{p}, 900, 600};
}

// Figs. 7.9/7.10: matching score and correct matches per descriptor, on the chosen union.
Plot descriptor_plot(const reg::StudyResult& r) {
  double max_score = 0.05, max_correct = 1;
  for (const auto& d : r.descriptors) {
    for (double s : d.matching_score) max_score = std::max(max_score, s);
    for (int c : d.correct_matches) max_correct = std::max(max_correct, static_cast<double>(c));
  }
  PlotPanel a{"Matching score per descriptor (fig. 7.9)", "pair", "matching score", 0.5, r.pair_names.size() + 0.5, 0, 1.1 * max_score, false, {}, {}};
  PlotPanel b{"Correct matches per descriptor (fig. 7.10)", "pair", "correct matches", 0.5, r.pair_names.size() + 0.5, 0, 1.1 * max_correct, false, {}, {}};
  for (std::size_t k = 0; k < r.descriptors.size(); ++k) {
    std::vector<double> c(r.descriptors[k].correct_matches.begin(), r.descriptors[k].correct_matches.end());
    a.series.push_back({r.descriptors[k].name, indices(r.pair_names.size()), r.descriptors[k].matching_score, colour(k), false, k >= 7, 1.5});
    b.series.push_back({r.descriptors[k].name, indices(r.pair_names.size()), c, colour(k), false, k >= 7, 1.5});
  }
  return {{a, b}, 900, 900};
}

// Figs. 7.17-7.23: recall vs 1-precision over the ratio threshold, without and with the windows.
Plot recall_plot(const reg::StudyResult& r) {
  PlotPanel p{"Recall vs 1-precision, mean over pairs (figs. 7.17-7.23)", "1 - precision", "recall", 0, 1, 0, 0.05, false, {}, {}};
  for (std::size_t k = 0; k < r.recall.size(); ++k) {
    PlotSeries s{r.recall[k].label, {}, {}, colour(k), false, false, 1.5};
    for (const auto& pt : r.recall[k].points) {
      s.x.push_back(pt.one_minus_precision);
      s.y.push_back(pt.recall);
      p.y_max = std::max(p.y_max, 1.1 * pt.recall);
    }
    p.series.push_back(s);
  }
  return {{p}, 900, 600};
}

// Fig. 7.24: e_rms after the features and after each area measure (failed pairs left out).
Plot erms_plot(const reg::StudyResult& r) {
  PlotPanel p{"e_rms after features and after area-based refinement (fig. 7.24)", "pair", "e_rms (px)", 0.5, r.pair_names.size() + 0.5, 0, 1, false, {}, {}};
  const std::pair<const char*, const std::vector<double>*> rows[] = {
      {"features", &r.erms.feature}, {"MI", &r.erms.mi}, {"NMI", &r.erms.nmi}, {"CC", &r.erms.cc}};
  for (std::size_t k = 0; k < 4; ++k) {
    PlotSeries s{rows[k].first, {}, {}, colour(k), true, false, 1.2};
    for (std::size_t i = 0; i < rows[k].second->size(); ++i)
      if (std::isfinite((*rows[k].second)[i])) {
        s.x.push_back(static_cast<double>(i + 1));
        s.y.push_back((*rows[k].second)[i]);
        p.y_max = std::max(p.y_max, 1.1 * (*rows[k].second)[i]);
      }
    p.series.push_back(s);
  }
  return {{p}, 900, 600};
}

int run_study_command(const StudyCliOptions& o) {
  StudyInput in = read_input(o.pairs);
  in.options.threads = o.threads;
  const reg::StudyResult r = reg::run_study(in.pairs, in.options);
  RegisterProfile profile{in.profile, r.chosen, in.options.descriptor};
  json::Json summary = {{"pairs", r.pair_names}, {"ranking", r.ranking}, {"source", fs::absolute(o.pairs).string()}};
  for (const auto& c : r.combinations)
    if (c.detectors == r.chosen) summary["mean_matching_score"] = c.mean_matching_score;
  const json::Json pj = profile_json(profile, summary);

  std::vector<std::unique_ptr<StagedPath>> staged;
  auto stage_text = [&](const fs::path& path, const std::string& text) {
    staged.push_back(std::make_unique<StagedPath>(path, StagedPath::Kind::kFile));
    std::ofstream f(staged.back()->staging(), std::ios::binary);
    f << text;
    if (!f.flush()) throw Error(ErrorCode::kInvalidInput, path.string() + ": cannot write");
  };
  auto stage_plot = [&](const std::string& name, const Plot& plot) {
    staged.push_back(std::make_unique<StagedPath>(o.out / name, StagedPath::Kind::kFile));
    write_plot_png(plot, staged.back()->staging());
  };
  stage_text(o.out / "study.json", study_json(r).dump(2) + "\n");
  stage_text(o.out / "profile.json", pj.dump(2) + "\n");
  stage_plot("repeatability.png", repeatability_plot(r));
  if (!r.descriptors.empty()) {
    stage_plot("descriptors.png", descriptor_plot(r));
    stage_plot("recall_precision.png", recall_plot(r));
    stage_plot("e_rms.png", erms_plot(r));
  }
  if (o.install) stage_text(profile_directory() / (in.profile + ".json"), pj.dump(2) + "\n");
  for (auto& s : staged) s->commit();
  const std::string chosen = join(r.chosen, "+");
  std::cerr << "register-study: " << r.pair_names.size() << " pairs; chose " << chosen << " with the " << in.options.descriptor
            << " descriptor; wrote " << o.out.string() << (o.install ? " and " + (profile_directory() / (in.profile + ".json")).string() : "")
            << "\n";
  return 0;
}

}  // namespace

void add_register_study_command(CLI::App& app) {
  auto o = std::make_shared<StudyCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "register-study",
      "select the detector combination for your own image pairs (thesis 5.2.2): repeatability per detector, density window, "
      "2-combinations ranked by dissimilarity, matching scores; writes study.json, profile.json (mrnav register --profile) and "
      "the plots of thesis figs. 7.8-7.24. Exit 2: bad input");
  cmd->add_option("PAIRS", o->pairs, "PAIRS.json: the pairs with their true transforms or landmarks (see docs/register.md)")->required();
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--threads", o->threads, "worker threads over the pairs (0: all cores)")->default_val(0)->check(CLI::Range(0, 256));
  cmd->add_flag("--install", o->install, "also write the profile as NAME.json into $MRNAV_PROFILE_DIR (default ~/.config/mrnav/profiles)");
  cmd->callback([o] {
    if (const int rc = run_study_command(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
