// The oocyte-om preset on generated streams (thesis 6.2): classification of
// tracked objects against ground truth on a held-out stream, one decision per
// object, the pole split, and the preset's pieces.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <iostream>
#include <set>

#include "classify/object_track.hpp"
#include "classify/oocyte_quality_check.hpp"
#include "classify/pipeline.hpp"
#include "classify/preset_oocyte_om.hpp"
#include "classify/synthetic_oocyte_stream.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

OocyteStreamOptions stream_options(unsigned seed, std::size_t frames) {
  OocyteStreamOptions o;
  o.seed = seed;
  o.frames = frames;
  return o;
}

// One held-out run shared by the tests below: trained on seed 11, run on seed 12.
struct HeldOutRun {
  std::unique_ptr<SyntheticOocyteStream> stream;
  std::vector<OocyteDecision> decisions;
  std::map<int, std::map<int, int>> truth_votes;  // decision track -> truth track -> frames
  std::map<int, std::string> truth_class;
  std::vector<std::pair<OocyteObject, OocyteTruth>> viable_views;  // fully in view, clear of the border
  std::size_t training_samples = 0;
};

const HeldOutRun& held_out() {
  static const HeldOutRun run = [] {
    HeldOutRun r;
    const Pipeline pipeline = Pipeline::from_json(oocyte_om_pipeline_json(), "oocyte-om");
    const SyntheticOocyteStream training(stream_options(11, 360));
    const TrainingSet set = oocyte_training_set(pipeline, training);
    r.training_samples = set.samples.size();
    const SvmClassifier model = SvmClassifier::train(set, oocyte_om_svm_parameters());
    r.stream = std::make_unique<SyntheticOocyteStream>(stream_options(12, 600));
    OocyteQualityCheck check(pipeline, model, r.stream->calibration());
    for (std::size_t k = 0; k < r.stream->frame_count(); ++k) {
      const OocyteFrame f = r.stream->frame(k);
      for (const auto& t : f.objects) r.truth_class[t.track_id] = t.class_name;
      const OocyteFrameResult res = check.process(k, f.grey);
      for (const OocyteObject& o : res.objects) {
        // The truth object whose centroid is nearest (within 40 px: cut-off views lag).
        const OocyteTruth* best = nullptr;
        double best_d = 40.0;
        for (const auto& t : f.objects) {
          const double d = std::hypot(t.centroid_px[0] - o.centroid_px[0], t.centroid_px[1] - o.centroid_px[1]);
          if (d < best_d) {
            best_d = d;
            best = &t;
          }
        }
        if (!best) continue;
        ++r.truth_votes[o.track_id][best->track_id];
        if (best->fully_in_view && !o.touches_border && best->kind == OocyteKind::kViable) r.viable_views.emplace_back(o, *best);
      }
    }
    r.decisions = check.finish();
    return r;
  }();
  return run;
}

int truth_of(const HeldOutRun& r, int decision_track) {
  const auto it = r.truth_votes.find(decision_track);
  if (it == r.truth_votes.end()) return -1;
  int best = -1, frames = 0;
  for (const auto& [truth, n] : it->second) {
    if (n > frames) {
      frames = n;
      best = truth;
    }
  }
  return best;
}

void check_agreement_per_track() {
  const HeldOutRun& r = held_out();
  ASSERT_GT(r.training_samples, 300u);
  const std::vector<int> seen = r.stream->fully_seen_tracks();
  ASSERT_GE(seen.size(), 80u);  // 600 frames at ~6 frames per object
  std::map<int, const OocyteDecision*> by_truth;
  for (const OocyteDecision& d : r.decisions) {
    const int t = truth_of(r, d.track.id);
    if (t > 0 && !by_truth.count(t)) by_truth[t] = &d;
  }
  std::size_t agree = 0, viable = 0;
  for (int t : seen) {
    ASSERT_TRUE(by_truth.count(t)) << "truth track " << t << " got no decision";
    agree += by_truth[t]->class_name == r.truth_class.at(t) ? 1 : 0;
    viable += r.truth_class.at(t) == "viable" ? 1 : 0;
  }
  const double agreement = static_cast<double>(agree) / static_cast<double>(seen.size());
  // The target: >= 98 % agreement (here at most 1 wrong in 50).
  EXPECT_GE(agreement, 0.98) << agree << " of " << seen.size();
  std::cout << "[ oocyte-om ] held-out agreement per track " << agree << " / " << seen.size() << " (" << viable << " viable), trained on "
            << r.training_samples << " views\n";
  // Both classes are well represented (the generator draws half viable).
  EXPECT_GT(viable, seen.size() / 4);
  EXPECT_LT(viable, 3 * seen.size() / 4);
}

void check_one_decision_per_object() {
  const HeldOutRun& r = held_out();
  std::map<int, int> decisions_per_truth;
  for (const OocyteDecision& d : r.decisions) {
    const int t = truth_of(r, d.track.id);
    ASSERT_GT(t, 0) << "decision " << d.track.id << " matches no object";
    ++decisions_per_truth[t];
    // A track holds one object: every frame of it matched the same truth object.
    const auto& votes = r.truth_votes.at(d.track.id);
    EXPECT_EQ(votes.size(), 1u) << "track " << d.track.id << " mixes objects";
    // An object is in view for up to 10-11 frames (4.74 mm at 30 mm/s +- 15 %, 60 fps, plus its own length).
    EXPECT_LE(d.track.observations.size(), 14u);
  }
  for (int t : r.stream->fully_seen_tracks()) {
    EXPECT_EQ(decisions_per_truth[t], 1) << "truth track " << t;
    if (decisions_per_truth[t] != 1) {
      for (const OocyteDecision& d : r.decisions) {
        if (truth_of(r, d.track.id) != t) continue;
        for (const auto& o : d.track.observations) {
          std::cerr << "  track " << d.track.id << " frame " << o.frame << " x " << o.centroid_px[0] << " y " << o.centroid_px[1] << " area "
                    << o.area_px << " border " << o.touches_border << "\n";
        }
      }
    }
  }
}

void check_pole_split() {
  const HeldOutRun& r = held_out();
  ASSERT_GT(r.viable_views.size(), 100u);
  double signed_sum = 0.0;
  double sum_fraction_error = 0.0, sum_angle_error = 0.0, worst_fraction = 0.0;
  std::size_t n = 0;
  for (const auto& [o, t] : r.viable_views) {
    ASSERT_TRUE(o.poles.both_poles);
    const double truth_fraction = static_cast<double>(t.dark_area_px) / static_cast<double>(t.dark_area_px + t.bright_area_px);
    const double fe = std::abs(o.poles.dark_fraction - truth_fraction);
    double ae = std::abs(o.poles.orientation_deg - t.pole_orientation_deg);
    ae = std::fmod(ae, 360.0);
    ae = std::min(ae, 360.0 - ae);
    sum_fraction_error += fe;
    signed_sum += o.poles.dark_fraction - truth_fraction;
    sum_angle_error += ae;
    worst_fraction = std::max(worst_fraction, fe);
    ++n;
  }
  // The segmented cell includes the motion-blur halo (12 px along x) that the
  // truth (the unblurred outline) does not, and the halo counts as bright
  // pole: the dark fraction comes out ~4 % low (measured 0.037 mean, 0.057
  // worst on seed 12); the bounds leave room for other seeds.
  EXPECT_LT(sum_fraction_error / static_cast<double>(n), 0.05) << "signed " << signed_sum / static_cast<double>(n);
  EXPECT_LT(worst_fraction, 0.1);
  std::cout << "[ oocyte-om ] pole split over " << n << " views: dark fraction error mean " << sum_fraction_error / static_cast<double>(n)
            << " (signed " << signed_sum / static_cast<double>(n) << "), worst " << worst_fraction << "; orientation error mean "
            << sum_angle_error / static_cast<double>(n) << " deg\n";
  // The centroid difference follows the boundary's normal; blur along x tilts it (measured 0.7 deg mean).
  EXPECT_LT(sum_angle_error / static_cast<double>(n), 3.0);
}

// One test over one held-out run (rendering and classifying ~1000 frames takes ~10 s in Release).
TEST(OocyteOm, HeldOutStreamPerTrackDecisionsAndPoles) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "renders and classifies ~1000 frames: minutes under ASan; the Release suite runs it";
#endif
  {
    SCOPED_TRACE("agreement with ground truth per track");
    check_agreement_per_track();
  }
  {
    SCOPED_TRACE("one decision per object");
    check_one_decision_per_object();
  }
  {
    SCOPED_TRACE("pole split");
    check_pole_split();
  }
}

TEST(OocyteOm, StreamIsDeterministicAndHasItsGeometry) {
  const SyntheticOocyteStream a(stream_options(5, 30)), b(stream_options(5, 30));
  const OocyteFrame fa = a.frame(17), fb = b.frame(17);
  EXPECT_EQ(fa.grey.voxels(), fb.grey.voxels());
  EXPECT_EQ(fa.grey.dims(), (std::array<std::size_t, 3>{640, 480, 1}));
  EXPECT_NEAR(a.pixel_size_m() * 640, 4.74e-3, 1e-12);
  // 30 mm/s at 60 fps: 0.5 mm per frame, 67.5 px; the spread is +-15 %.
  for (const auto& o : a.objects()) {
    EXPECT_NEAR(o.speed_px_per_s / 60.0, 67.5, 67.5 * 0.15 + 1e-9);
  }
  const SyntheticOocyteStream c(stream_options(6, 30));
  EXPECT_NE(c.frame(17).grey.voxels(), fa.grey.voxels());
  EXPECT_THROW(a.frame(30), Error);
}

TEST(OocyteOm, LumenExcludesTheTubeWalls) {
  const SyntheticOocyteStream s(stream_options(3, 2));
  const Volume<float> cal = s.calibration();
  const PixelRect roi = find_tube_lumen(cal, 8);
  const auto inner = s.tube_inner_rows_px();
  // The lumen's rows lie within the inner walls, 8 px in (+-2 px for the wall's dark line).
  EXPECT_NEAR(static_cast<double>(roi.y0), inner[0] + 8, 3.0);
  EXPECT_NEAR(static_cast<double>(roi.y1), inner[1] - 8, 3.0);
  EXPECT_EQ(roi.x0, 0u);
  EXPECT_EQ(roi.x1, 639u);
}

TEST(OocyteOm, CalibratedThresholdNeedsACalibrationAndMatchingFrames) {
  const Pipeline p = Pipeline::from_json(oocyte_om_pipeline_json(), "oocyte-om");
  const SyntheticOocyteStream s(stream_options(3, 2));
  const OocyteFrame f = s.frame(1);
  PipelineState none;
  EXPECT_THROW(p.run(f.grey, nullptr, &none), Error);
  EXPECT_THROW(p.run(f.grey, nullptr, nullptr), Error);
  PipelineState state;
  VolumeGeometry small = s.geometry();
  small.dims = {320, 240, 1};
  state.set_calibration(Volume<float>(small, 1.0f));
  try {
    p.run(f.grey, nullptr, &state);
    FAIL() << "frame and calibration sizes differ";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("differ"), std::string::npos) << e.what();
  }
  // The empty tube is empty.
  PipelineState good;
  good.set_calibration(s.calibration());
  const Volume<float> empty = s.calibration();
  EXPECT_TRUE(p.run(empty, nullptr, &good).objects.empty());
}

TEST(OocyteOm, FeaturesAreSizeOverHalfRoiAndRoundnessTimes18) {
  const Pipeline p = Pipeline::from_json(oocyte_om_pipeline_json(), "oocyte-om");
  EXPECT_EQ(p.feature_names(), (std::vector<std::string>{"size_half_roi", "roundness"}));
  const SyntheticOocyteStream s(stream_options(4, 120));
  PipelineState state;
  state.set_calibration(s.calibration());
  const PixelRect roi = find_tube_lumen(s.calibration(), 8);
  std::size_t checked = 0;
  for (std::size_t k = 0; k < s.frame_count() && checked < 5; k += 3) {
    const PipelineResult r = p.run(s.frame(k).grey, nullptr, &state);
    for (std::size_t c = 0; c < r.objects.size(); ++c) {
      EXPECT_DOUBLE_EQ(r.feature_rows[c][0], static_cast<double>(r.objects[c].voxel_count) / (static_cast<double>(roi.pixels()) / 2.0));
      EXPECT_DOUBLE_EQ(r.feature_rows[c][1], 18.0 * r.objects[c].roundness);
      ++checked;
    }
  }
  EXPECT_GE(checked, 5u);
  // A scale for a feature not in the list is an error.
  json::Json g = oocyte_om_pipeline_json();
  g["nodes"][3]["params"]["scales"] = {{"pc_e", 2.0}};
  EXPECT_THROW(Pipeline::from_json(g, "bad"), Error);
}

TEST(OocyteOm, SvmWithoutRangeScalingKeepsTheWeighting) {
  TrainingSet set{{"a", "b"}, {}, {}, {}};
  for (int i = 0; i < 20; ++i) {
    set.add({0.1 * i, 18.0 * (i % 2 ? 0.95 : 0.7)}, i % 2);
  }
  const SvmClassifier m = SvmClassifier::train(set, oocyte_om_svm_parameters());
  const json::Json j = m.to_json();
  EXPECT_EQ(j["range_scaling"], false);
  EXPECT_EQ(j["scaling"]["lower"], (std::vector<double>{-1.0, -1.0}));
  EXPECT_EQ(j["C"], 0.5);
  EXPECT_EQ(j["gamma"], 1.0);
  const SvmClassifier back = SvmClassifier::from_json(j, "model");
  EXPECT_FALSE(back.parameters().range_scaling);
  EXPECT_EQ(back.predict(std::vector<double>{0.5, 17.1}).label, 1);
  EXPECT_EQ(back.predict(std::vector<double>{0.5, 12.6}).label, 0);
}

TEST(ObjectTracker, FollowsObjectsAlongTheFlowAndDecidesOnce) {
  TrackerOptions o;
  ObjectTracker tracker(o);
  std::vector<ObjectTrack> closed;
  // Two objects 200 px apart moving 65 px/frame; the first is a defect (negative scores).
  for (std::size_t f = 0; f < 12; ++f) {
    std::vector<TrackObservation> d;
    const double xa = 10.0 + 65.0 * static_cast<double>(f), xb = xa - 200.0;
    if (xa < 640) d.push_back({0, 0, {xa, 240.0}, {}, 100, xa < 60 || xa > 580, 0, -1.0});
    if (xb > 0 && xb < 640) d.push_back({0, 1, {xb, 250.0}, {}, 100, xb < 60 || xb > 580, 1, 0.5 + 0.01 * static_cast<double>(f)});
    const std::vector<int> ids = tracker.update(f, d, closed);
    EXPECT_EQ(ids.size(), d.size());
  }
  std::vector<ObjectTrack> rest = tracker.finish();
  closed.insert(closed.end(), rest.begin(), rest.end());
  ASSERT_EQ(closed.size(), 2u);
  std::sort(closed.begin(), closed.end(), [](const ObjectTrack& a, const ObjectTrack& b) { return a.id < b.id; });
  EXPECT_EQ(closed[0].label, 0);
  EXPECT_EQ(closed[1].label, 1);
  EXPECT_EQ(closed[0].observations.size(), 10u);  // x = 10 .. 595
  // Border views do not vote.
  EXPECT_LT(closed[0].voting_observations, closed[0].observations.size());
  EXPECT_THROW(tracker.update(3, {}, closed), Error);  // frames must increase
}

TEST(ObjectTracker, AGapLongerThanAllowedStartsANewTrack) {
  TrackerOptions o;
  o.max_missed_frames = 1;
  ObjectTracker tracker(o);
  std::vector<ObjectTrack> closed;
  tracker.update(0, {{0, 0, {100.0, 200.0}, {}, 50, false, 1, 1.0}}, closed);
  tracker.update(2, {{0, 0, {235.0, 200.0}, {}, 50, false, 1, 1.0}}, closed);  // one frame missed: same track
  EXPECT_EQ(tracker.open_tracks(), 1u);
  const auto ids = tracker.update(6, {{0, 0, {505.0, 200.0}, {}, 50, false, 1, 1.0}}, closed);  // three missed: closed
  EXPECT_EQ(closed.size(), 1u);
  EXPECT_EQ(ids[0], 2);
  EXPECT_THROW(ObjectTracker(TrackerOptions{{0.0, 0.0}}), Error);
}

}  // namespace
}  // namespace mrnav::classify
