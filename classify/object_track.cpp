#include "classify/object_track.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "core/error.hpp"

namespace mrnav::classify {

ObjectTracker::ObjectTracker(const TrackerOptions& options) : options_(options) {
  const double n = std::hypot(options_.flow_direction[0], options_.flow_direction[1]);
  if (!(n > 0.0) || !std::isfinite(n)) throw Error(ErrorCode::kInvalidInput, "object tracker: the flow direction is zero or not finite");
  options_.flow_direction = {options_.flow_direction[0] / n, options_.flow_direction[1] / n};
  if (!(options_.gate_along_px >= 0.0 && options_.gate_across_px >= 0.0)) {
    throw Error(ErrorCode::kInvalidInput, "object tracker: gates must be >= 0");
  }
}

std::array<double, 2> ObjectTracker::predict(const Open& open, std::size_t frame) const {
  const auto& obs = open.track.observations;
  const TrackObservation& last = obs.back();
  std::array<double, 2> step{options_.flow_direction[0] * options_.flow_px_per_frame, options_.flow_direction[1] * options_.flow_px_per_frame};
  // The mean step between the first and last observations clear of the
  // border: a cell entering or leaving the frame is cut off, and its
  // centroid moves slower than the cell.
  const TrackObservation* first_inside = nullptr;
  const TrackObservation* last_inside = nullptr;
  for (const auto& o : obs) {
    if (o.touches_border) continue;
    if (!first_inside) first_inside = &o;
    last_inside = &o;
  }
  if (first_inside && last_inside->frame > first_inside->frame) {
    const double frames = static_cast<double>(last_inside->frame - first_inside->frame);
    step = {(last_inside->centroid_px[0] - first_inside->centroid_px[0]) / frames,
            (last_inside->centroid_px[1] - first_inside->centroid_px[1]) / frames};
  }
  const double k = static_cast<double>(frame - last.frame);
  return {last.centroid_px[0] + k * step[0], last.centroid_px[1] + k * step[1]};
}

std::vector<int> ObjectTracker::update(std::size_t frame, const std::vector<TrackObservation>& detections, std::vector<ObjectTrack>& closed) {
  if (started_ && frame <= last_frame_) {
    throw Error(ErrorCode::kInvalidInput, "object tracker: frame " + std::to_string(frame) + " after frame " + std::to_string(last_frame_) +
                                              " (frames must increase)");
  }
  started_ = true;
  last_frame_ = frame;
  // Close tracks missing too long before this frame.
  for (auto it = open_.begin(); it != open_.end();) {
    if (frame - it->last_seen > options_.max_missed_frames + 1) {
      closed.push_back(decide(std::move(it->track)));
      it = open_.erase(it);
    } else {
      ++it;
    }
  }
  // Candidate pairs within the gates, nearest first.
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;  // distance, track, detection
  const auto& f = options_.flow_direction;
  for (std::size_t t = 0; t < open_.size(); ++t) {
    const auto p = predict(open_[t], frame);
    for (std::size_t d = 0; d < detections.size(); ++d) {
      const double rx = detections[d].centroid_px[0] - p[0], ry = detections[d].centroid_px[1] - p[1];
      const double along = rx * f[0] + ry * f[1], across = -rx * f[1] + ry * f[0];
      if (std::abs(along) <= options_.gate_along_px && std::abs(across) <= options_.gate_across_px) {
        pairs.emplace_back(std::hypot(along, across), t, d);
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> ids(detections.size(), 0);
  std::vector<bool> track_taken(open_.size(), false);
  for (const auto& [distance, t, d] : pairs) {
    if (track_taken[t] || ids[d] != 0) continue;
    track_taken[t] = true;
    ids[d] = open_[t].track.id;
    TrackObservation o = detections[d];
    o.frame = frame;
    open_[t].track.observations.push_back(o);
    open_[t].last_seen = frame;
  }
  // A detection left over within the gates of a track matched in this frame
  // is a piece of the same object (a cell cut in two by the image border or
  // the threshold): it takes that track's id and does not vote.
  for (const auto& [distance, t, d] : pairs) {
    if (ids[d] == 0 && track_taken[t]) ids[d] = open_[t].track.id;
  }
  for (std::size_t d = 0; d < detections.size(); ++d) {
    if (ids[d] != 0) continue;
    Open o;
    o.track.id = next_id_++;
    TrackObservation obs = detections[d];
    obs.frame = frame;
    o.track.observations.push_back(obs);
    o.last_seen = frame;
    ids[d] = o.track.id;
    open_.push_back(std::move(o));
  }
  return ids;
}

std::vector<ObjectTrack> ObjectTracker::finish() {
  std::vector<ObjectTrack> out;
  for (Open& o : open_) out.push_back(decide(std::move(o.track)));
  open_.clear();
  std::sort(out.begin(), out.end(), [](const ObjectTrack& a, const ObjectTrack& b) { return a.id < b.id; });
  return out;
}

ObjectTrack ObjectTracker::decide(ObjectTrack track) const {
  std::vector<const TrackObservation*> votes;
  for (const auto& o : track.observations) {
    if (!o.touches_border) votes.push_back(&o);
  }
  if (votes.empty()) {
    for (const auto& o : track.observations) votes.push_back(&o);
  }
  double sum = 0.0;
  std::size_t positive = 0;
  for (const TrackObservation* o : votes) {
    sum += o->decision_value;
    positive += o->label == options_.positive_label ? 1 : 0;
  }
  track.voting_observations = votes.size();
  track.decision_value = sum / static_cast<double>(votes.size());
  const bool mean_positive = track.decision_value > 0.0;
  if (options_.decision == TrackDecision::kMajority && 2 * positive != votes.size()) {
    track.label = 2 * positive > votes.size() ? options_.positive_label : options_.negative_label;
  } else {
    track.label = mean_positive ? options_.positive_label : options_.negative_label;
  }
  return track;
}

json::Json to_json(const ObjectTrack& track) {
  json::Json frames = json::Json::array();
  for (const auto& o : track.observations) {
    frames.push_back({{"frame", o.frame},
                      {"centroid_px", {o.centroid_px[0], o.centroid_px[1]}},
                      {"bbox_px", {o.bbox_px[0], o.bbox_px[1], o.bbox_px[2], o.bbox_px[3]}},
                      {"area_px", o.area_px},
                      {"touches_border", o.touches_border},
                      {"label", o.label},
                      {"decision_value", o.decision_value}});
  }
  return {{"track", track.id},
          {"label", track.label},
          {"score", track.decision_value},
          {"first_frame", track.first_frame()},
          {"last_frame", track.last_frame()},
          {"voting_frames", track.voting_observations},
          {"frames", frames}};
}

}  // namespace mrnav::classify
