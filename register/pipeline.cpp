#include "register/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "core/wall_clock.hpp"
#include "register/descriptors.hpp"
#include "register/levelling.hpp"
#include "register/patch_sampler.hpp"

namespace mrnav::reg {
namespace {

using Clock = std::chrono::steady_clock;

struct Described {
  Features features;
  DescriptorMatrix descriptors;
};

Described describe(const PreparedImage& img, const std::vector<std::unique_ptr<Detector>>& detectors,
                   const DescriptorExtractor& extractor, const DetectorOptions& detection, StageTimings& t) {
  auto t0 = Clock::now();
  if (detectors.size() == 1 && detectors[0]->name() == "sift" && extractor.name() == "sift") {
    DescribedFeatures joint = sift_detect_and_describe(img.u8, detection.max_features, detection.min_scale_px);
    t.detect_s += seconds_since(t0);  // detection and description in one pass, booked as detection
    return {std::move(joint.features), std::move(joint.descriptors)};
  }
  Features f = detect_union(detectors, img.u8);
  const bool need_orientation = std::any_of(f.begin(), f.end(), [](const Feature& x) { return !x.has_orientation(); });
  if (need_orientation) f = assign_orientations(PatchSampler(img.u8), f);
  t.detect_s += seconds_since(t0);
  t0 = Clock::now();
  Described d;
  d.descriptors = extractor.compute(img.u8, f);
  d.features = std::move(f);
  t.describe_s += seconds_since(t0);
  return d;
}

}  // namespace

std::vector<std::vector<std::string>> ranked_detector_profiles() {
  // Thesis 7.3.1/7.3.2: SIFT is the best single package; Hessian-Laplace ranks first
  // in repeatability and its union with SURF ("Hes-Surf") was the preferred
  // combination; MSER regions complement both. Without VLFeat the covdet profiles are skipped.
  return {{"sift"}, {"hessian-laplace", "surf"}, {"sift", "mser"}, {"surf"}, {"harris-laplace", "mser"}};
}

PreparedImage prepare_image(const cv::Mat& values, const std::string& what) {
  if (values.empty() || values.type() != CV_32F) throw Error(ErrorCode::kInvalidInput, what + ": expects a non-empty CV_32F image");
  std::vector<float> v;
  const int step = std::max(1, static_cast<int>(std::sqrt(values.total() / 50000.0)));
  for (int r = 0; r < values.rows; r += step)
    for (int c = 0; c < values.cols; c += step)
      if (std::isfinite(values.at<float>(r, c))) v.push_back(values.at<float>(r, c));
  if (v.size() < 16) throw Error(ErrorCode::kInvalidInput, what + ": too few finite values");
  std::sort(v.begin(), v.end());
  float lo = v[v.size() / 200], hi = v[v.size() - 1 - v.size() / 200];
  if (!(hi > lo)) {  // a mostly flat image: fall back to the full range
    lo = v.front();
    hi = v.back();
  }
  if (!(hi > lo)) throw Error(ErrorCode::kInvalidInput, what + ": the image is constant, there is no structure to register");
  PreparedImage p;
  cv::Mat clean = values.clone();
  cv::patchNaNs(clean, lo);
  clean.convertTo(p.f32, CV_32F, 1.0 / (hi - lo), -lo / (hi - lo));
  cv::min(p.f32, 1.0, p.f32);
  cv::max(p.f32, 0.0, p.f32);
  p.f32.convertTo(p.u8, CV_8U, 255.0);
  return p;
}

RegistrationResult register_images(const cv::Mat& base_values, const cv::Mat& target_values, const RegistrationOptions& o) {
  const auto t_start = Clock::now();
  RegistrationResult r;
  r.model = o.fit.model;
  auto t0 = Clock::now();
  const PreparedImage base = prepare_image(base_values, "base image");
  const PreparedImage target = prepare_image(target_values, "target image");
  r.timings.preprocess_s = seconds_since(t0);
  const auto extractor = make_descriptor(o.descriptor);
  if (o.detector_profiles.empty()) throw Error(ErrorCode::kInvalidInput, "register: no detector profile given");

  RobustFitResult best_fit;
  std::vector<Eigen::Vector2d> best_t, best_b;
  for (const auto& profile : o.detector_profiles) {
    std::vector<std::unique_ptr<Detector>> detectors;
    try {
      for (const auto& name : profile) detectors.push_back(make_detector(name, o.detection));
    } catch (const Error& e) {
      if (e.code() != ErrorCode::kUnavailable || o.detector_profiles.size() == 1) throw;
      log::info("register: skipping profile ", join(profile, "+"), ": ", e.what());
      continue;
    }
    ++r.profiles_tried;
    const Described b = describe(base, detectors, *extractor, o.detection, r.timings);
    const Described t = describe(target, detectors, *extractor, o.detection, r.timings);
    t0 = Clock::now();
    const auto matches = match_descriptors(b.descriptors, t.descriptors, o.matching);
    const auto windowed = apply_prior_window(matches, b.features, t.features, o.prior);
    r.timings.match_s += seconds_since(t0);
    t0 = Clock::now();
    Points pt, pb;
    for (const Match& m : windowed) {
      pt.push_back(t.features[static_cast<std::size_t>(m.target)].position_px);
      pb.push_back(b.features[static_cast<std::size_t>(m.base)].position_px);
    }
    RobustFitResult fit = fit_robust(pt, pb, o.fit);
    r.timings.fit_s += seconds_since(t0);
    log::info("register: profile ", join(profile, "+"), ": ", b.features.size(), " / ", t.features.size(), " features, ", matches.size(),
              " matches, ", windowed.size(), " in the prior window, ", fit.found ? std::to_string(fit.distinct_inliers) + " consistent" : fit.failure);
    r.base_features = static_cast<int>(b.features.size());
    r.target_features = static_cast<int>(t.features.size());
    r.matches = static_cast<int>(matches.size());
    r.matches_after_prior = static_cast<int>(windowed.size());
    if (fit.found) {
      r.profile = join(profile, "+");
      best_fit = std::move(fit);
      best_t = std::move(pt);
      best_b = std::move(pb);
      break;
    }
    r.failure = "profile " + join(profile, "+") + ": " + fit.failure;
  }
  if (!best_fit.found) {
    if (r.profiles_tried == 0) r.failure = "no detector profile is available in this build";
    r.timings.total_s = seconds_since(t_start);
    return r;
  }
  r.found = true;
  r.failure.clear();
  r.T_feature = r.T_base_target = best_fit.T_base_target;
  r.distinct_inliers = best_fit.distinct_inliers;
  std::vector<bool> inlier(best_t.size(), false);
  for (int i : best_fit.inliers) {
    r.inliers.push_back({best_t[static_cast<std::size_t>(i)], best_b[static_cast<std::size_t>(i)]});
    inlier[static_cast<std::size_t>(i)] = true;
  }
  for (std::size_t i = 0; i < best_t.size(); ++i)
    if (!inlier[i]) r.rejected.push_back({best_t[i], best_b[i]});

  if (o.refine) {
    t0 = Clock::now();
    r.refinement = refine_area(base.f32, target.f32, o.fit.model, r.T_feature, o.refinement);
    r.T_base_target = r.refinement.T_base_target;
    r.timings.refine_s = seconds_since(t0);
  }
  double sum = 0;
  for (const auto& p : r.inliers) sum += (apply_transform(r.T_base_target, p.target_px) - p.base_px).squaredNorm();
  r.e_consistency_px = std::sqrt(sum / static_cast<double>(r.inliers.size()));
  r.timings.total_s = seconds_since(t_start);
  return r;
}

cv::Mat levelled_values(const Scan& scan, bool level_afm) {
  if (scan.modality != Modality::kAfm || !level_afm) return scan.image.pixels;
  const cv::Mat rows = align_row_medians(scan.image.pixels);
  return subtract_ground(rows, fit_ground_polynomial(rows));
}

RegistrationResult register_scans(const Scan& base, const Scan& target, const RegistrationOptions& o) {
  const auto t0 = Clock::now();
  const cv::Mat b = levelled_values(base, o.level_afm);
  const cv::Mat t = levelled_values(target, o.level_afm);
  const double level_s = seconds_since(t0);
  RegistrationResult r = register_images(b, t, o);
  r.timings.preprocess_s += level_s;
  r.timings.total_s += level_s;
  return r;
}

}  // namespace mrnav::reg
