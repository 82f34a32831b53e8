#include "register/study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "register/descriptors.hpp"
#include "register/detectors.hpp"
#include "register/patch_sampler.hpp"
#include "register/pipeline.hpp"
#include "register/prior_window.hpp"
#include "register/synthetic.hpp"
#include "register/transform_model.hpp"

namespace mrnav::reg {
namespace {

// fn(i) for each pair i on o.threads workers (0: the hardware's); fn(i) writes only pair i's slots.
template <typename Fn>
void for_each_pair(int n_pairs, const StudyOptions& o, Fn fn) {
  const auto n = static_cast<std::size_t>(n_pairs);
  parallel_for(n, worker_threads(static_cast<unsigned>(std::max(0, o.threads)), n), [&](std::size_t i) { fn(static_cast<int>(i)); });
}

struct PairData {
  PreparedImage base, target;
  ImageSize base_size, target_size;
  std::vector<Features> base_features, target_features;  // per detector
};

Features union_of(const std::vector<Features>& per_detector, const std::vector<int>& which) {
  Features out;
  for (std::size_t k = 0; k < which.size(); ++k)
    for (Feature f : per_detector[static_cast<std::size_t>(which[k])]) {
      f.detector = static_cast<int>(k);
      out.push_back(f);
    }
  return out;
}

struct Described {
  Features features;
  DescriptorMatrix descriptors;
};

Described describe(const cv::Mat& u8, Features f, const DescriptorExtractor& extractor) {
  f = assign_orientations(PatchSampler(u8), f);
  Described d;
  d.descriptors = extractor.compute(u8, f);
  d.features = std::move(f);
  return d;
}

struct Matched {
  Described b, t;
  std::vector<Match> matches;
};

Matched match_union(const PairData& p, const std::vector<int>& which, const DescriptorExtractor& extractor, double ratio) {
  Matched m;
  m.b = describe(p.base.u8, union_of(p.base_features, which), extractor);
  m.t = describe(p.target.u8, union_of(p.target_features, which), extractor);
  MatchOptions mo;
  mo.ratio = ratio;
  m.matches = match_descriptors(m.b.descriptors, m.t.descriptors, mo);
  return m;
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

namespace {

// One study: the pairs, the detectors and what each step leaves for the next (thesis 5.2.2).
struct StudyRun {
  StudyRun(const std::vector<StudyPair>& pairs_in, const StudyOptions& options) : pairs(pairs_in), o(options) {
    if (pairs.empty()) throw Error(ErrorCode::kInvalidInput, "register-study: no image pairs");
    names = o.detectors;
    if (names.empty())
      for (const auto& n : detector_names())
        if (n != "random") names.push_back(n);
    det_options.max_features = o.max_features;
    det_options.random_seed = o.seed;
    for (const auto& n : names) detectors.push_back(make_detector(n, det_options));  // unknown names fail before any work
    selection_descriptor = make_descriptor(o.descriptor);
    n_pairs = static_cast<int>(pairs.size());
    n_det = names.size();
    r.descriptor = o.descriptor;
    for (const auto& p : pairs) r.pair_names.push_back(p.name);
  }

  void detect_and_measure_repeatability() {
    // 1. Features and repeatability, per pair in parallel.
    data.resize(pairs.size());
    std::vector<std::vector<double>> rep(pairs.size(), std::vector<double>(n_det)), density(pairs.size(), std::vector<double>(n_det));
    Progress progress("register-study: features of every detector, pairs", pairs.size());
    for_each_pair(n_pairs, o, [&](int i) {
      const StudyPair& sp = pairs[static_cast<std::size_t>(i)];
      PairData& d = data[static_cast<std::size_t>(i)];
      d.base = prepare_image(sp.base_f32, sp.name + ": base");
      d.target = prepare_image(sp.target_f32, sp.name + ": target");
      d.base_size = {d.base.u8.cols, d.base.u8.rows};
      d.target_size = {d.target.u8.cols, d.target.u8.rows};
      const double mpx_b = d.base.u8.total() / 1e6, mpx_t = d.target.u8.total() / 1e6;
      for (std::size_t k = 0; k < n_det; ++k) {
        d.base_features.push_back(detectors[k]->detect(d.base.u8));
        d.target_features.push_back(detectors[k]->detect(d.target.u8));
        rep[static_cast<std::size_t>(i)][k] =
            repeatability(d.base_features[k], d.target_features[k], sp.T_base_target, d.base_size, d.target_size).repeatability;
        density[static_cast<std::size_t>(i)][k] = 0.5 * (d.base_features[k].size() / mpx_b + d.target_features[k].size() / mpx_t);
      }
      progress.advance();
    });
    for (std::size_t k = 0; k < n_det; ++k) {
      DetectorStudy ds;
      ds.name = names[k];
      for (int i = 0; i < n_pairs; ++i) {
        ds.repeatability.push_back(rep[static_cast<std::size_t>(i)][k]);
        ds.features_per_mpx.push_back(density[static_cast<std::size_t>(i)][k]);
      }
      ds.mean_repeatability = mean(ds.repeatability);
      ds.mean_features_per_mpx = mean(ds.features_per_mpx);
      ds.kept = ds.mean_features_per_mpx >= o.min_features_per_mpx && ds.mean_features_per_mpx <= o.max_features_per_mpx;
      r.detectors.push_back(ds);
    }
  }

  void rank_detectors_and_combinations() {
    // 2./3. The density window, the ranking (stable: ties keep the given order).
    for (std::size_t k = 0; k < n_det; ++k)
      if (r.detectors[k].kept) ranked.push_back(static_cast<int>(k));
    if (ranked.empty())
      throw Error(ErrorCode::kInvalidInput, "register-study: no detector gives between " + std::to_string(o.min_features_per_mpx) + " and " +
                                                std::to_string(o.max_features_per_mpx) + " features per megapixel on these pairs");
    std::stable_sort(ranked.begin(), ranked.end(), [&](int a, int b) {
      return r.detectors[static_cast<std::size_t>(a)].mean_repeatability > r.detectors[static_cast<std::size_t>(b)].mean_repeatability;
    });
    for (int k : ranked) r.ranking.push_back(names[static_cast<std::size_t>(k)]);
    const int top = std::min(static_cast<int>(ranked.size()), std::max(2, o.combination_candidates));
    for (int a = 0; a < top; ++a)
      for (int b = a + 1; b < top; ++b) combos.push_back({ranked[static_cast<std::size_t>(a)], ranked[static_cast<std::size_t>(b)]});
    std::vector<std::vector<double>> inter(combos.size(), std::vector<double>(pairs.size()));
    for_each_pair(n_pairs, o, [&](int i) {
      const PairData& d = data[static_cast<std::size_t>(i)];
      for (std::size_t c = 0; c < combos.size(); ++c) {
        const auto a = static_cast<std::size_t>(combos[c][0]), b = static_cast<std::size_t>(combos[c][1]);
        const double rb = repeatability(d.base_features[a], d.base_features[b], Eigen::Matrix3d::Identity(), d.base_size, d.base_size).repeatability;
        const double rt =
            repeatability(d.target_features[a], d.target_features[b], Eigen::Matrix3d::Identity(), d.target_size, d.target_size).repeatability;
        inter[c][static_cast<std::size_t>(i)] = 0.5 * (rb + rt);
      }
    });
    for (std::size_t c = 0; c < combos.size(); ++c) {
      CombinationStudy cs;
      for (int k : combos[c]) cs.detectors.push_back(names[static_cast<std::size_t>(k)]);
      cs.inter_repeatability = mean(inter[c]);
      cs.rank_score = 0.5 * (r.detectors[static_cast<std::size_t>(combos[c][0])].mean_repeatability +
                             r.detectors[static_cast<std::size_t>(combos[c][1])].mean_repeatability) *
                      (1.0 - cs.inter_repeatability);
      r.combinations.push_back(cs);
    }
    std::vector<std::size_t> order(combos.size());
    for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return r.combinations[a].rank_score > r.combinations[b].rank_score; });
    {
      std::vector<CombinationStudy> cs;
      std::vector<std::vector<int>> cc;
      for (std::size_t c : order) {
        cs.push_back(r.combinations[c]);
        cc.push_back(combos[c]);
      }
      r.combinations = std::move(cs);
      combos = std::move(cc);
    }
  }

  void match_candidates() {
    // 4. Matching scores of the best combinations and of the best single detector.
    std::vector<std::vector<int>> candidates;
    std::vector<std::vector<std::string>> candidate_names;
    for (std::size_t c = 0; c < combos.size() && static_cast<int>(c) < o.matched_combinations; ++c) {
      candidates.push_back(combos[c]);
      candidate_names.push_back(r.combinations[c].detectors);
    }
    candidates.push_back({ranked[0]});
    candidate_names.push_back({r.ranking[0]});
    std::vector<std::vector<MatchingScore>> scores(candidates.size(), std::vector<MatchingScore>(pairs.size()));
    Progress progress("register-study: matching the best combinations, pairs", pairs.size());
    for_each_pair(n_pairs, o, [&](int i) {
      const PairData& d = data[static_cast<std::size_t>(i)];
      for (std::size_t c = 0; c < candidates.size(); ++c) {
        const Matched m = match_union(d, candidates[c], *selection_descriptor, 0.8);
        scores[c][static_cast<std::size_t>(i)] = matching_score(m.matches, m.b.features, m.t.features, pairs[static_cast<std::size_t>(i)].T_base_target,
                                                                d.base_size, d.target_size);
      }
      progress.advance();
    });
    double best = -1;
    int best_total = -1;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      std::vector<double> s;
      int total = 0;
      for (const auto& x : scores[c]) {
        s.push_back(x.score);
        total += x.correct;
      }
      if (c < candidates.size() - 1) {
        CombinationStudy& cs = r.combinations[c];
        cs.matched = true;
        cs.matching_score = s;
        for (const auto& x : scores[c]) cs.correct_matches.push_back(x.correct);
        cs.mean_matching_score = mean(s);
        cs.total_correct = total;
      }
      const double m = mean(s);
      if (m > best + 1e-12 || (std::abs(m - best) <= 1e-12 && total > best_total)) {
        best = m;
        best_total = total;
        r.chosen = candidate_names[c];
      }
    }
    log::info("register-study: chose ", join(r.chosen, "+"), " (mean matching score ", best, ")");
  }

  void evaluate_chosen() {
    // 5. The evaluation of the chosen union.
    std::vector<int> chosen;
    for (const auto& n : r.chosen) chosen.push_back(static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin()));
    std::vector<std::unique_ptr<DescriptorExtractor>> extractors;
    for (const auto& n : o.descriptors) {
      try {
        extractors.push_back(make_descriptor(n));
      } catch (const Error& e) {
        if (e.code() != ErrorCode::kUnavailable) throw;
        log::info("register-study: skipping descriptor ", n, ": ", e.what());
      }
    }
    std::vector<std::vector<MatchingScore>> dscores(extractors.size(), std::vector<MatchingScore>(pairs.size()));
    std::vector<double> thresholds;
    for (int k = 0; k <= 10; ++k) thresholds.push_back(0.5 + 0.05 * k);
    std::vector<std::vector<RecallPrecisionPoint>> plain(pairs.size()), windowed(pairs.size());
    r.erms.feature.assign(pairs.size(), 0);
    r.erms.mi = r.erms.nmi = r.erms.cc = r.erms.feature;
    for_each_pair(n_pairs, o, [&](int i) {
      const PairData& d = data[static_cast<std::size_t>(i)];
      const Eigen::Matrix3d& T = pairs[static_cast<std::size_t>(i)].T_base_target;
      for (std::size_t e = 0; e < extractors.size(); ++e) {
        const Matched m = match_union(d, chosen, *extractors[e], 0.8);
        dscores[e][static_cast<std::size_t>(i)] = matching_score(m.matches, m.b.features, m.t.features, T, d.base_size, d.target_size);
      }
      // Recall vs 1-precision over the ratio threshold, and with the windows the truth implies.
      const Matched all = match_union(d, chosen, *selection_descriptor, 1.0);
      const int corr = repeatability(all.b.features, all.t.features, T, d.base_size, d.target_size).correspondences;
      plain[static_cast<std::size_t>(i)] = recall_precision(all.matches, all.b.features, all.t.features, T, corr, thresholds);
      PriorWindow w;
      w.scale = std::sqrt(std::abs(T.topLeftCorner<2, 2>().determinant()));
      w.rotation_rad = std::atan2(T(1, 0), T(0, 0));
      const auto kept = apply_prior_window(all.matches, all.b.features, all.t.features, w);
      windowed[static_cast<std::size_t>(i)] = recall_precision(kept, all.b.features, all.t.features, T, corr, thresholds);
      // e_rms after the features, then after each area measure from the same start.
      RegistrationOptions ro;
      ro.detector_profiles = {r.chosen};
      ro.descriptor = o.descriptor;
      ro.detection = det_options;
      ro.fit.seed = o.seed;
      ro.refine = false;
      const RegistrationResult reg = register_images(pairs[static_cast<std::size_t>(i)].base_f32, pairs[static_cast<std::size_t>(i)].target_f32, ro);
      const double inf = std::numeric_limits<double>::infinity();
      auto erms = [&](const Eigen::Matrix3d& Te) { return rms_transfer_error(Te, T, d.base_size, d.target_size); };
      const auto idx = static_cast<std::size_t>(i);
      r.erms.feature[idx] = reg.found ? erms(reg.T_feature) : inf;
      for (auto [measure, slot] : {std::pair{SimilarityMeasure::kMi, &r.erms.mi}, std::pair{SimilarityMeasure::kNmi, &r.erms.nmi},
                                   std::pair{SimilarityMeasure::kCc, &r.erms.cc}}) {
        if (!reg.found) {
          (*slot)[idx] = inf;
          continue;
        }
        AreaRefineOptions ao;
        ao.measure = measure;
        (*slot)[idx] = erms(refine_area(d.base.f32, d.target.f32, ro.fit.model, reg.T_feature, ao).T_base_target);
      }
    });
    for (std::size_t e = 0; e < extractors.size(); ++e) {
      DescriptorStudy ds;
      ds.name = std::string(extractors[e]->name());
      for (const auto& x : dscores[e]) {
        ds.matching_score.push_back(x.score);
        ds.correct_matches.push_back(x.correct);
        ds.total_correct += x.correct;
      }
      ds.mean_matching_score = mean(ds.matching_score);
      r.descriptors.push_back(ds);
    }
    for (const auto& [label, curves] : {std::pair{std::string("no windows"), &plain}, std::pair{std::string("scale/orientation windows"), &windowed}}) {
      RecallCurve c;
      c.label = label;
      for (std::size_t k = 0; k < thresholds.size(); ++k) {
        RecallPrecisionPoint p;
        p.ratio_threshold = thresholds[k];
        for (const auto& per_pair : *curves) {
          p.recall += per_pair[k].recall / n_pairs;
          p.one_minus_precision += per_pair[k].one_minus_precision / n_pairs;
        }
        c.points.push_back(p);
      }
      r.recall.push_back(c);
    }
  }

  const std::vector<StudyPair>& pairs;
  const StudyOptions& o;
  std::vector<std::string> names;  // of the detectors
  DetectorOptions det_options;
  std::vector<std::unique_ptr<Detector>> detectors;
  std::unique_ptr<DescriptorExtractor> selection_descriptor;
  int n_pairs = 0;
  std::size_t n_det = 0;
  StudyResult r;
  std::vector<PairData> data;                 // step 1: per pair, the features of every detector
  std::vector<int> ranked;                    // step 2: detectors in the density window, best repeatability first
  std::vector<std::vector<int>> combos;       // step 3: pairs of the top detectors, best rank score first
};

}  // namespace

StudyResult run_study(const std::vector<StudyPair>& pairs, const StudyOptions& o) {
  StudyRun study(pairs, o);
  study.detect_and_measure_repeatability();
  study.rank_detectors_and_combinations();
  study.match_candidates();
  if (o.evaluate) study.evaluate_chosen();
  return std::move(study.r);
}

std::vector<StudyPair> synthetic_study_pairs(int count, unsigned seed, int size_px) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<StudyPair> out;
  for (int i = 0; i < count; ++i) {
    SceneOptions so;
    so.width_px = so.height_px = size_px;
    so.objects_per_side = 8 + static_cast<int>(u(rng) * 6);
    so.seed = seed * 1000 + static_cast<unsigned>(i);
    const cv::Mat scene = render_scene(so);
    const double angle = (u(rng) - 0.5) * M_PI / 3, scale = 0.85 + 0.3 * u(rng);
    const double c = (size_px - 1) / 2.0;
    Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  // about the centre, plus a shift of up to 5 %
    T.topLeftCorner<2, 2>() << scale * std::cos(angle), -scale * std::sin(angle), scale * std::sin(angle), scale * std::cos(angle);
    const Eigen::Vector2d shift((u(rng) - 0.5) * 0.1 * size_px, (u(rng) - 0.5) * 0.1 * size_px);
    T.topRightCorner<2, 1>() = Eigen::Vector2d(c, c) - T.topLeftCorner<2, 2>() * Eigen::Vector2d(c, c) + shift;
    ModalityEffects e;
    e.dilation_x_px = e.dilation_y_px = static_cast<int>(u(rng) * 3);
    e.ramp_intensity = 0.5 * u(rng);
    e.noise_sigma = 0.02 + 0.04 * u(rng);
    e.noise_seed = so.seed + 7;
    const SyntheticPair p = make_synthetic_pair(scene, T, size_px, size_px, e);
    out.push_back({"synthetic-" + std::to_string(i + 1), p.base, p.target, p.T_base_target});
  }
  return out;
}

}  // namespace mrnav::reg
