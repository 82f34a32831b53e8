#include "classify/oocyte_quality_check.hpp"

#include <algorithm>
#include <cmath>

#include "classify/preset_oocyte_om.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

// The calibrated_threshold node's background, made by the first run.
const CalibratedBackground& background_of(const PipelineState& state, const std::string& where) {
  if (state.calibrated_backgrounds.size() != 1) {
    throw Error(ErrorCode::kInvalidInput, where + ": the pipeline needs exactly one calibrated_threshold node for the pole split");
  }
  return state.calibrated_backgrounds.begin()->second;
}

std::array<int, 4> bbox_of(const ObjectFeatures& f) {
  return {static_cast<int>(f.bbox_min_ijk[0]), static_cast<int>(f.bbox_min_ijk[1]), static_cast<int>(f.bbox_max_ijk[0]),
          static_cast<int>(f.bbox_max_ijk[1])};
}

std::array<double, 2> centroid_of(const ObjectFeatures& f, const VolumeGeometry& g) {
  const Eigen::Vector3d ijk = g.patient_to_index(f.centroid_patient_m);
  return {ijk.x(), ijk.y()};
}

}  // namespace

std::string oocyte_class_name(int label) { return label == kOocyteViableLabel ? "viable" : "defect"; }

int oocyte_class_label(const std::string& class_name) {
  if (class_name == "viable") return kOocyteViableLabel;
  if (class_name == "defect") return kOocyteDefectLabel;
  throw Error(ErrorCode::kInvalidInput, "oocyte class \"" + class_name + "\": expected viable or defect");
}

OocyteQualityCheck::OocyteQualityCheck(Pipeline pipeline, SvmClassifier model, Volume<float> calibration, const OocyteCheckOptions& options)
    : pipeline_(std::move(pipeline)), model_(std::move(model)), options_(options), tracker_(options.tracking) {
  model_.require_features(pipeline_.feature_names(), "oocyte quality check");
  state_.set_calibration(std::move(calibration));
}

OocyteFrameResult OocyteQualityCheck::process(std::size_t frame_index, const Volume<float>& frame) {
  const std::string where = "oocyte quality check, frame " + std::to_string(frame_index);
  PipelineResult r = pipeline_.run(frame, &model_, &state_);
  const std::vector<PoleSplit> poles = split_poles(r.components, background_of(state_, where), frame, options_.pole_threshold);
  OocyteFrameResult out;
  out.frame = frame_index;
  std::vector<TrackObservation> detections;
  for (std::size_t c = 0; c < r.objects.size(); ++c) {
    const ObjectFeatures& f = r.objects[c];
    OocyteObject o;
    o.label = r.predictions[c].label;
    o.score = r.predictions[c].decision_value;
    o.class_name = pipeline_.classes().empty() ? oocyte_class_name(o.label) : pipeline_.class_name(o.label);
    o.centroid_px = centroid_of(f, frame.geometry());
    o.bbox_px = bbox_of(f);
    o.area_px = f.voxel_count;
    o.touches_border = f.touches_border;
    o.features = r.feature_rows[c];
    o.poles = poles[c];
    TrackObservation t;
    t.object = c;
    t.centroid_px = o.centroid_px;
    t.bbox_px = o.bbox_px;
    t.area_px = o.area_px;
    t.touches_border = o.touches_border;
    t.label = o.label;
    t.decision_value = o.score;
    detections.push_back(t);
    out.objects.push_back(std::move(o));
  }
  std::vector<ObjectTrack> closed;
  const std::vector<int> ids = tracker_.update(frame_index, detections, closed);
  for (std::size_t c = 0; c < ids.size(); ++c) {
    out.objects[c].track_id = ids[c];
    observed_[ids[c]].emplace(std::make_pair(frame_index, c), out.objects[c]);
  }
  for (const ObjectTrack& t : closed) ready_.push_back(decide(t));
  out.components = std::move(r.components);
  return out;
}

OocyteDecision OocyteQualityCheck::decide(const ObjectTrack& track) {
  OocyteDecision d;
  d.track = track;
  d.class_name = pipeline_.classes().empty() ? oocyte_class_name(track.label) : pipeline_.class_name(track.label);
  auto it = observed_.find(track.id);
  std::vector<const OocyteObject*> seen;  // aligned with the track's observations
  if (it != observed_.end()) {
    for (const TrackObservation& o : track.observations) {
      auto at = it->second.find({o.frame, o.object});
      if (at != it->second.end()) seen.push_back(&at->second);
    }
  }
  // The largest view clear of the border (else the largest): the cell's own shape and poles.
  std::size_t best = 0;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const bool better_class = !seen[i]->touches_border && seen[best]->touches_border;
    const bool same_class = seen[i]->touches_border == seen[best]->touches_border;
    if (better_class || (same_class && seen[i]->area_px > seen[best]->area_px)) best = i;
  }
  if (seen.size() == track.observations.size() && !seen.empty()) {
    d.poles = seen[best]->poles;
    d.centroid_px = seen[best]->centroid_px;
    d.bbox_px = seen[best]->bbox_px;
    d.features = seen[best]->features;
    d.frame = track.observations[best].frame;
  }
  if (it != observed_.end()) observed_.erase(it);
  return d;
}

std::vector<OocyteDecision> OocyteQualityCheck::take_decisions() {
  std::vector<OocyteDecision> out = std::move(ready_);
  ready_.clear();
  return out;
}

std::vector<OocyteDecision> OocyteQualityCheck::finish() {
  for (const ObjectTrack& t : tracker_.finish()) ready_.push_back(decide(t));
  std::vector<OocyteDecision> out = take_decisions();
  std::sort(out.begin(), out.end(), [](const OocyteDecision& a, const OocyteDecision& b) { return a.track.id < b.track.id; });
  return out;
}

json::Json to_json(const OocyteDecision& d, const std::vector<std::string>& feature_names) {
  json::Json features = json::Json::object();
  for (std::size_t i = 0; i < feature_names.size() && i < d.features.size(); ++i) features[feature_names[i]] = d.features[i];
  json::Json j = to_json(d.track);
  j["class"] = d.class_name;
  j["centroid_px"] = {d.centroid_px[0], d.centroid_px[1]};
  j["bbox_px"] = {d.bbox_px[0], d.bbox_px[1], d.bbox_px[2], d.bbox_px[3]};
  j["frame"] = d.frame;
  j["features"] = features;
  j["poles"] = {{"dark_px", d.poles.dark_px},
                {"bright_px", d.poles.bright_px},
                {"dark_fraction", d.poles.dark_fraction},
                {"orientation_deg", d.poles.orientation_deg},
                {"both_poles", d.poles.both_poles}};
  return j;
}

TrainingSet oocyte_training_set(const Pipeline& pipeline, const Volume<float>& calibration, const std::vector<LabelledFrame>& frames) {
  TrainingSet set;
  set.feature_names = pipeline.feature_names();
  PipelineState state;
  state.set_calibration(calibration);
  constexpr double kNearPx = 20.0;
  for (const LabelledFrame& lf : frames) {
    const PipelineResult r = pipeline.run(*lf.grey, nullptr, &state);
    const Volume<std::int32_t> labels = r.components.label_volume();
    for (const auto& [centroid, class_name] : lf.objects) {
      const auto x = static_cast<long>(std::lround(centroid[0])), y = static_cast<long>(std::lround(centroid[1]));
      int c = -1;
      if (x >= 0 && y >= 0 && x < static_cast<long>(labels.dims()[0]) && y < static_cast<long>(labels.dims()[1])) {
        c = labels(static_cast<std::size_t>(x), static_cast<std::size_t>(y), 0) - 1;
      }
      if (c < 0) {
        double nearest = kNearPx;
        for (std::size_t k = 0; k < r.objects.size(); ++k) {
          const auto p = centroid_of(r.objects[k], lf.grey->geometry());
          const double dist = std::hypot(p[0] - centroid[0], p[1] - centroid[1]);
          if (dist < nearest) {
            nearest = dist;
            c = static_cast<int>(k);
          }
        }
      }
      if (c < 0 || r.objects[static_cast<std::size_t>(c)].touches_border) continue;
      set.add(r.feature_rows[static_cast<std::size_t>(c)], pipeline.classes().empty() ? oocyte_class_label(class_name) : pipeline.class_label(class_name));
    }
  }
  return set;
}

TrainingSet oocyte_training_set(const Pipeline& pipeline, const SyntheticOocyteStream& stream, std::size_t stride) {
  std::vector<OocyteFrame> frames;
  for (std::size_t k = 0; k < stream.frame_count(); k += std::max<std::size_t>(1, stride)) frames.push_back(stream.frame(k));
  std::vector<LabelledFrame> labelled;
  for (const OocyteFrame& f : frames) {
    LabelledFrame lf;
    lf.grey = &f.grey;
    for (const OocyteTruth& t : f.objects) {
      if (t.fully_in_view) lf.objects.emplace_back(t.centroid_px, t.class_name);
    }
    labelled.push_back(std::move(lf));
  }
  return oocyte_training_set(pipeline, stream.calibration(), labelled);
}

}  // namespace mrnav::classify
