#include "sim/frame_imager.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/wall_clock.hpp"
#include "sim/image_noise.hpp"

namespace mrnav::sim {
namespace {

constexpr double kRaster_s = 10e-6;  // the builders' block raster

// Everything of a request that changes the sequence as played (the lobe only by its duration).
std::string request_key(const mri::ImagingRequest& r) {
  const mri::SequenceParams& p = r.params;
  const mri::Encoding& e = p.encoding;
  std::ostringstream k;
  k.precision(12);
  k << r.sequence << ' ' << static_cast<int>(e.plane) << ' ' << e.matrix[0] << 'x' << e.matrix[1] << 'x' << e.matrix[2]
    << ' ' << e.fov_m.transpose() << ' ' << e.center_m.transpose() << ' ' << e.slice_thickness_m << ' ' << p.te_s << ' '
    << p.tr_s << ' ' << p.flip_rad << ' ' << p.bandwidth_Hz_per_px << ' ' << static_cast<int>(p.rf_shape) << ' '
    << p.rf_duration_s << ' ' << p.dummy_scans << ' '
    << (r.propulsion_per_tr ? r.propulsion_per_tr->duration_s() : 0.0);
  return k.str();
}

}  // namespace

PlayedSequence play_sequence(const mri::ImagingRequest& request) {
  if (const std::string why = fast_model_unsupported_reason(request.sequence); !why.empty())
    throw Error(ErrorCode::kInvalidInput, "imaging.sequence: the simulated scanner images with the fast model: " + why);
  if (request.sequence == "bssfp" && request.propulsion_per_tr && request.propulsion_per_tr->duration_s() > 0.0)
    throw Error(ErrorCode::kInvalidInput,
                "imaging.sequence: bssfp cannot interleave propulsion per TR (the lobe unbalances its steady state); "
                "use gre or ssfse");
  PlayedSequence p;
  p.name = request.sequence;
  mri::SequenceParams params = request.params;
  const mri::BuiltSequence imaging = mri::build_sequence(request.sequence, params);
  p.lobe_offset_s = imaging.tr_s;
  if (request.propulsion_per_tr && request.propulsion_per_tr->duration_s() > 0.0) {
    // The lobe plays after each TR's imaging block: the builder pads TR by its duration (on the raster).
    const double lobe_s = std::ceil(request.propulsion_per_tr->duration_s() / kRaster_s - 1e-9) * kRaster_s;
    params.tr_s = imaging.tr_s + lobe_s;
    p.built = mri::build_sequence(request.sequence, params);
  } else {
    p.built = imaging;
  }
  p.fast = fast_sequence(request.sequence, p.built);
  p.repetition_s = p.built.tr_s;
  p.duration_s = p.built.sequence.duration_s();
  const std::size_t ny = p.built.encoding.matrix[1], nz = p.built.encoding.matrix[2];
  p.k_center_s = p.fast.line_time_s.at(ny / 2 + ny * (nz / 2));
  return p;
}

FrameImager::FrameImager(Scene scene, FrameImagerOptions options)
    : scene_(std::move(scene)), options_(std::move(options)) {}

FrameImager::~FrameImager() = default;

const PlayedSequence& FrameImager::prepare(const mri::ImagingRequest& request) {
  const std::string key = request_key(request);
  prepare_wall_s_ = 0.0;
  if (model_ && key == key_) return played_;
  const auto t0 = std::chrono::steady_clock::now();
  played_ = play_sequence(request);
  model_ = std::make_unique<FastScanner>(scene_, played_.fast, options_.sampling, options_.fast);
  key_ = key;
  // Noise relative to the brightest tissue of the object-free image (its 99th percentile, so the
  // band-limited ringing at edges does not set the level).
  noise_sigma_ = 0.0;
  if (options_.snr > 0.0) {
    const Volume<float> tissue = model_->tissue_image().magnitude();
    std::vector<float> v = tissue.voxels();
    const auto q = v.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), q, v.end());
    noise_sigma_ = sim::noise_sigma(*q, options_.snr);
  }
  prepare_wall_s_ = seconds_since(t0);
  return played_;
}

Volume<float> FrameImager::image(const std::function<std::vector<Eigen::Vector3d>(double)>& centres) {
  if (!model_) throw Error(ErrorCode::kInvalidInput, "frame imager: image() before prepare()");
  if (options_.motion_segments <= 1) return image_at(centres(played_.k_center_s));
  const auto t0 = std::chrono::steady_clock::now();
  return finish(model_->image_during(centres, options_.motion_segments), t0);
}

Volume<float> FrameImager::image_at(const std::vector<Eigen::Vector3d>& centres) {
  if (!model_) throw Error(ErrorCode::kInvalidInput, "frame imager: image() before prepare()");
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < centres.size(); ++i) model_->set_object_center(i, centres[i]);
  return finish(model_->image(), t0);
}

double FrameImager::noise_sigma() const {
  if (!model_) throw Error(ErrorCode::kInvalidInput, "frame imager: noise_sigma() before prepare()");
  return noise_sigma_;
}

const PlayedSequence& FrameImager::played() const {
  if (!model_) throw Error(ErrorCode::kInvalidInput, "frame imager: played() before prepare()");
  return played_;
}

Volume<std::uint8_t> FrameImager::material_roi(const std::string& material, int margin_voxels) const {
  if (!model_) throw Error(ErrorCode::kInvalidInput, "frame imager: material_roi() before prepare()");
  const VolumeGeometry g = model_->tissue_image().complex.geometry();
  // A voxel is inside when its centre is and its whole extent across the slices is (a 2D slice's
  // thickness, a 3D partition's): a slice or partition that the water surface or a wall cuts holds
  // partial volume the model of a uniform medium does not predict. Its ends are taken a hair within
  // its faces, so that a face on a wall counts as inside. Measured: on rise-3d, whose 10 mm
  // partitions meet the surface, the fits were biased by up to 3.5 mm there (localisation mean 1.80
  // -> 1.40 mm); the same rule in plane, where voxels are thinner and the data near walls help,
  // raised channel-flow's mean from 0.38 to 0.45 mm and the parcours' worst of four seeds from 0.96
  // to 1.00 mm.
  Volume<std::uint8_t> inside(g, 0);
  constexpr double kWithin = 0.499;  // of a voxel from its centre
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i) {
        bool all = true;
        for (const double dk : {0.0, -kWithin, kWithin})
          all = all && scene_.material_at(g.index_to_patient(Eigen::Vector3d(double(i), double(j), double(k) + dk))).name == material;
        inside(i, j, k) = all;
      }
  // Erode: a voxel stays when every voxel within the margin (clamped at the edges) is inside.
  Volume<std::uint8_t> roi(g, 0);
  const long m = margin_voxels, mk = g.dims[2] > 1 ? m : 0;
  auto clamp = [](long v, std::size_t n) { return static_cast<std::size_t>(std::clamp<long>(v, 0, long(n) - 1)); };
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i) {
        bool all = true;
        for (long dk = -mk; dk <= mk && all; ++dk)
          for (long dj = -m; dj <= m && all; ++dj)
            for (long di = -m; di <= m && all; ++di)
              all = inside(clamp(long(i) + di, g.dims[0]), clamp(long(j) + dj, g.dims[1]), clamp(long(k) + dk, g.dims[2])) != 0;
        roi(i, j, k) = all;
      }
  return roi;
}

Volume<float> FrameImager::finish(mri::Image img, std::chrono::steady_clock::time_point t0) {
  if (noise_sigma_ > 0.0) add_complex_noise(img, noise_sigma_, options_.seed * 1000003u + frames_);
  ++frames_;
  Volume<float> out = img.magnitude();
  image_wall_s_ = seconds_since(t0);
  return out;
}

}  // namespace mrnav::sim
