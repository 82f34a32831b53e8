#pragma once
// Per-object tracks across the frames an object is in view (thesis 6.2.2:
// oocytes stay in scope for up to 10 frames at 60 fps and 30 mm/s), so each
// object gets one decision instead of one per frame.
//
// Association: nearest centroid along the flow. Each open track predicts its
// next centroid (last centroid + its velocity: the mean step of its
// observations clear of the image border, or the expected flow step before
// it has two such); a detection
// joins the open track whose prediction is nearest, when the residual is
// within gate_along_px along the flow and gate_across_px across it
// (greedy by distance, one detection per track and frame; a further
// detection within a matched track's gates is a piece of that object, gets
// its id and does not vote). Unmatched detections open tracks; a track missing for more than max_missed_frames
// frames is closed and decided.
//
// Decision: the mean SVM decision value over the observations that count
// (those not touching the image border, where a cell is cut off and its
// shape is not its own; all observations when none is inside), or the
// majority of their labels (ties: the mean decision's sign).

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/json.hpp"

namespace mrnav::classify {

struct TrackObservation {
  std::size_t frame = 0;
  std::size_t object = 0;                 // index among the frame's objects
  std::array<double, 2> centroid_px{};    // x, y
  std::array<int, 4> bbox_px{};           // x0, y0, x1, y1
  std::size_t area_px = 0;
  bool touches_border = false;
  int label = 0;
  double decision_value = 0.0;            // > 0: the larger label
};

struct ObjectTrack {
  int id = 0;                              // 1, 2, ... in order of opening
  std::vector<TrackObservation> observations;
  std::size_t voting_observations = 0;     // how many the decision used
  int label = 0;
  double decision_value = 0.0;             // mean over the voting observations
  std::size_t first_frame() const { return observations.front().frame; }
  std::size_t last_frame() const { return observations.back().frame; }
};

enum class TrackDecision { kMeanDecision, kMajority };

struct TrackerOptions {
  std::array<double, 2> flow_direction{1.0, 0.0};  // unit vector, image coordinates
  double flow_px_per_frame = 67.5;                  // 30 mm/s / 60 fps / 7.4 um
  double gate_along_px = 50.0;                      // of the prediction's residual
  double gate_across_px = 30.0;
  std::size_t max_missed_frames = 1;
  TrackDecision decision = TrackDecision::kMeanDecision;
  int positive_label = 1, negative_label = 0;       // decision > 0 / <= 0 (for kMeanDecision and ties)
};

class ObjectTracker {
 public:
  // Throws mrnav::Error(kInvalidInput) for a zero flow direction, negative gates.
  explicit ObjectTracker(const TrackerOptions& options = {});

  // The detections of frame `frame` (frames must increase; kInvalidInput
  // otherwise). Returns each detection's track id, and appends the tracks
  // this frame closed to `closed`.
  std::vector<int> update(std::size_t frame, const std::vector<TrackObservation>& detections, std::vector<ObjectTrack>& closed);
  // Closes and decides every open track (the end of the stream).
  std::vector<ObjectTrack> finish();
  std::size_t open_tracks() const { return open_.size(); }

 private:
  struct Open {
    ObjectTrack track;
    std::size_t last_seen = 0;
  };
  ObjectTrack decide(ObjectTrack track) const;
  std::array<double, 2> predict(const Open& open, std::size_t frame) const;
  TrackerOptions options_;
  std::vector<Open> open_;
  int next_id_ = 1;
  bool started_ = false;
  std::size_t last_frame_ = 0;
};

json::Json to_json(const ObjectTrack& track);

}  // namespace mrnav::classify
