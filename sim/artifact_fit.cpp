#include "sim/artifact_fit.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "core/fft.hpp"

namespace mrnav::sim {
namespace {

// The volume's voxels the patch covers around a home voxel, with their place in the patch.
struct PatchSamples {
  std::vector<double> y;
  std::vector<std::size_t> at;  // index into the predicted patch
};

PatchSamples gather(const ArtifactModel& model, const Volume<float>& v, const Volume<std::uint8_t>* mask,
                    const std::array<long, 3>& home) {
  PatchSamples s;
  const std::array<std::size_t, 3>& pd = model.patch_dims();
  const std::array<std::size_t, 3>& vd = v.dims();
  for (std::size_t k = 0; k < pd[2]; ++k)
    for (std::size_t j = 0; j < pd[1]; ++j)
      for (std::size_t i = 0; i < pd[0]; ++i) {
        const long p[3] = {home[0] + static_cast<long>(i) - static_cast<long>(pd[0] / 2),
                           home[1] + static_cast<long>(j) - static_cast<long>(pd[1] / 2),
                           home[2] + static_cast<long>(k) - static_cast<long>(pd[2] / 2)};
        bool inside = true;
        for (int a = 0; a < 3; ++a) inside = inside && p[a] >= 0 && p[a] < static_cast<long>(vd[static_cast<std::size_t>(a)]);
        if (!inside) continue;
        const std::size_t vi = v.linear_index(static_cast<std::size_t>(p[0]), static_cast<std::size_t>(p[1]), static_cast<std::size_t>(p[2]));
        if (mask && mask->voxels()[vi] == 0) continue;
        const double y = v.voxels()[vi];
        if (!std::isfinite(y)) continue;
        s.y.push_back(y);
        s.at.push_back(i + pd[0] * (j + pd[1] * k));
      }
  return s;
}

// The variable-projection residual y - a m over the samples, a = <y, m> / <m, m>.
struct Evaluation {
  Eigen::VectorXd r;
  double scale = 0.0, rss = std::numeric_limits<double>::infinity();
};

Evaluation project(const PatchSamples& s, const std::vector<double>& m) {
  double ym = 0.0, mm = 0.0;
  for (std::size_t n = 0; n < s.y.size(); ++n) {
    ym += s.y[n] * m[s.at[n]];
    mm += m[s.at[n]] * m[s.at[n]];
  }
  Evaluation e;
  e.scale = mm > 0.0 ? ym / mm : 0.0;
  e.r.resize(static_cast<Eigen::Index>(s.y.size()));
  for (std::size_t n = 0; n < s.y.size(); ++n) e.r[static_cast<Eigen::Index>(n)] = s.y[n] - e.scale * m[s.at[n]];
  e.rss = e.r.squaredNorm();
  return e;
}

double explained_of(const PatchSamples& s, const Evaluation& e) {
  const double n = static_cast<double>(s.y.size());
  double mean = 0.0, total = 0.0;
  for (double y : s.y) mean += y / n;
  for (double y : s.y) total += (y - mean) * (y - mean);
  return total > 0.0 ? 1.0 - e.rss / total : 0.0;
}

// The voxel nearest to a patient position along the model's observable axes (one 2D slice: that
// slice) and the position's offset from it, in voxels; nullopt for a position that is not finite.
struct HomeVoxel {
  std::array<long, 3> index;
  Eigen::Vector3d fraction;
};

std::optional<HomeVoxel> home_voxel(const ArtifactModel& model, const VolumeGeometry& g, const Eigen::Vector3d& p_patient_m) {
  Eigen::Vector3d start = g.patient_to_index(p_patient_m);
  if (model.observable_axes() == 2) start.z() = 0.0;
  if (!start.allFinite()) return std::nullopt;
  HomeVoxel h{{std::lround(start.x()), std::lround(start.y()), std::lround(start.z())}, Eigen::Vector3d::Zero()};
  for (int a = 0; a < 3; ++a) h.fraction[a] = start[a] - static_cast<double>(h.index[static_cast<std::size_t>(a)]);
  return h;
}

// The homes of the whole-voxel search: within +-2 voxels along each observable axis.
std::vector<std::array<long, 3>> nearby_homes(const ArtifactModel& model, const std::array<long, 3>& home) {
  std::vector<std::array<long, 3>> out;
  const int reach_z = model.observable_axes() == 3 ? 2 : 0;
  for (int dz = -reach_z; dz <= reach_z; ++dz)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) out.push_back({home[0] + dx, home[1] + dy, home[2] + dz});
  return out;
}

// The best whole-voxel match of the object's predicted patch `m0` (at its home voxel) within +-2
// voxels of the voxel nearest to `start`: the explained fraction there (-inf: no patch fits).
double coarse_explained(const ArtifactModel& model, const Volume<float>& volume, const Volume<std::uint8_t>* mask,
                        const Eigen::Vector3d& start_patient_m, const std::vector<double>& m0) {
  double best = -std::numeric_limits<double>::infinity();
  const std::optional<HomeVoxel> start = home_voxel(model, volume.geometry(), start_patient_m);
  if (!start) return best;
  for (const std::array<long, 3>& h : nearby_homes(model, start->index)) {
    const PatchSamples s = gather(model, volume, mask, h);
    if (s.y.size() < 16) continue;
    const Evaluation e = project(s, m0);
    if (e.scale > 0.0) best = std::max(best, explained_of(s, e));
  }
  return best;
}

}  // namespace

std::vector<Eigen::Vector3d> template_peaks(const ArtifactModel& model, const Volume<float>& volume,
                                            const Volume<std::uint8_t>* mask, std::size_t count) {
  const std::array<std::size_t, 3>& n = volume.dims();
  const std::size_t total = volume.voxels().size();
  if (total == 0 || total > (std::size_t{1} << 24) || count == 0) return {};
  std::vector<float> inside;
  for (std::size_t i = 0; i < total; ++i)
    if ((!mask || mask->voxels()[i]) && std::isfinite(volume.voxels()[i])) inside.push_back(volume.voxels()[i]);
  if (inside.empty()) return {};
  std::nth_element(inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(inside.size() / 2), inside.end());
  const double median = inside[inside.size() / 2];
  std::vector<std::complex<double>> y(total, 0.0), t(total, 0.0);
  for (std::size_t i = 0; i < total; ++i)
    if ((!mask || mask->voxels()[i]) && std::isfinite(volume.voxels()[i])) y[i] = volume.voxels()[i] - median;
  // The predicted artifact at the home voxel, its offsets from the home wrapped onto the volume.
  std::vector<double> m0;
  model.predict(Eigen::Vector3d::Zero(), m0);
  const std::array<std::size_t, 3>& pd = model.patch_dims();
  for (std::size_t k = 0; k < pd[2]; ++k)
    for (std::size_t j = 0; j < pd[1]; ++j)
      for (std::size_t i = 0; i < pd[0]; ++i) {
        const std::size_t q[3] = {i, j, k};
        std::size_t at[3];
        for (std::size_t a = 0; a < 3; ++a) {
          const long off = static_cast<long>(q[a]) - static_cast<long>(pd[a] / 2), na = static_cast<long>(n[a]);
          at[a] = static_cast<std::size_t>(((off % na) + na) % na);
        }
        t[at[0] + n[0] * (at[1] + n[1] * at[2])] += m0[i + pd[0] * (j + pd[1] * k)] - 1.0;
      }
  fft::transform(y, n, fft::Direction::kForward);
  fft::transform(t, n, fft::Direction::kForward);
  for (std::size_t i = 0; i < total; ++i) y[i] *= std::conj(t[i]);
  fft::transform(y, n, fft::Direction::kBackward);  // y[h] = sum over x of (v[x] - median) t[x - h]
  std::vector<double> score(total);
  for (std::size_t i = 0; i < total; ++i) score[i] = y[i].real();
  const double apart = 0.25 * static_cast<double>(std::min(pd[0], pd[1]));
  std::vector<Eigen::Vector3d> peaks_index, out;
  std::vector<std::size_t> order(total);
  for (std::size_t i = 0; i < total; ++i) order[i] = i;
  const std::size_t look = std::min(total, std::max<std::size_t>(64, 32 * count));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(look), order.end(),
                    [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
  for (std::size_t r = 0; r < look && out.size() < count; ++r) {
    const std::size_t i = order[r];
    if (!(score[i] > 0.0)) break;
    const Eigen::Vector3d ijk(static_cast<double>(i % n[0]), static_cast<double>((i / n[0]) % n[1]), static_cast<double>(i / (n[0] * n[1])));
    bool near = false;
    for (const Eigen::Vector3d& p : peaks_index) near = near || (p - ijk).cwiseAbs().maxCoeff() < apart;
    if (near) continue;
    peaks_index.push_back(ijk);
    out.push_back(volume.geometry().index_to_patient(ijk));
  }
  return out;
}

ArtifactFit fit_artifact(const ArtifactModel& model, const Volume<float>& volume, const Eigen::Vector3d& start_patient_m,
                         const Volume<std::uint8_t>* mask, const ArtifactFitOptions& options) {
  ArtifactFit fit;
  const VolumeGeometry& g = volume.geometry();
  const int p = model.observable_axes();
  const std::optional<HomeVoxel> start = home_voxel(model, g, start_patient_m);
  if (!start) return fit;
  std::vector<double> m;
  // Whole-voxel shifts first: the prediction at the start's fraction, moved by +-2 voxels (the
  // prediction of a home voxel n further on is the same patch read n further on), for each start
  // motion (at rest, and the prior); LM starts from the best pair.
  std::vector<Eigen::Vector3d> motion_starts_vox{Eigen::Vector3d::Zero()};
  if (options.fit_motion && options.motion_prior_vox && !options.motion_prior_vox->isZero())
    motion_starts_vox.push_back(*options.motion_prior_vox);
  const Eigen::Vector3d frac = start->fraction;
  std::array<long, 3> home = start->index;
  Eigen::Vector3d motion_start_vox = Eigen::Vector3d::Zero();
  PatchSamples samples;
  double best = std::numeric_limits<double>::infinity();
  const std::vector<std::array<long, 3>> homes = nearby_homes(model, start->index);
  for (const Eigen::Vector3d& motion : motion_starts_vox) {
    model.predict(frac, m, motion);
    for (const std::array<long, 3>& h : homes) {
      PatchSamples s = gather(model, volume, mask, h);
      if (s.y.size() < 16) continue;
      const Evaluation e = project(s, m);
      // Compare per voxel: patches near the edge hold fewer.
      const double per_voxel = e.rss / static_cast<double>(s.y.size());
      if (e.scale > 0.0 && per_voxel < best) best = per_voxel, home = h, samples = std::move(s), motion_start_vox = motion;
    }
  }
  if (samples.y.size() < 16) return fit;

  // Levenberg-Marquardt on the sub-voxel offset from the home voxel (and the motion: parameters p..).
  const int motion_axes = !options.fit_motion ? 0 : model.acquisition().is_3d ? p : 2;  // 2D: in plane
  const int np = p + motion_axes;
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(np);
  for (int a = 0; a < p; ++a) delta[a] = frac[a];
  for (int a = 0; a < motion_axes; ++a) delta[p + a] = motion_start_vox[a];
  auto evaluate = [&](const Eigen::VectorXd& d) {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    for (int a = 0; a < p; ++a) position[a] = d[a];
    Eigen::Vector3d moved = Eigen::Vector3d::Zero();
    for (int a = 0; a < motion_axes; ++a) moved[a] = d[p + a];
    model.predict(position, m, moved);
    return project(samples, m);
  };
  Evaluation current = evaluate(delta);
  Eigen::MatrixXd jac(static_cast<Eigen::Index>(samples.y.size()), np);
  constexpr double kStep = 0.02;  // voxels: the forward-difference step
  double lambda = 1e-3;
  auto jacobian = [&] {
    for (int a = 0; a < np; ++a) {
      Eigen::VectorXd d = delta;
      d[a] += kStep;
      jac.col(a) = (evaluate(d).r - current.r) / kStep;
    }
  };
  jacobian();
  // The patch is centred on the home voxel: when the fit has moved more than half a voxel from it,
  // the home follows (and the patch with it), so the result does not depend on where it started.
  int recentred = 0;
  auto recentre = [&] {
    std::array<long, 3> shift{0, 0, 0};
    for (int a = 0; a < p; ++a) shift[static_cast<std::size_t>(a)] = std::lround(delta[a]);
    if (shift == std::array<long, 3>{0, 0, 0} || recentred >= 4) return false;
    std::array<long, 3> h = home;
    for (int a = 0; a < 3; ++a) h[static_cast<std::size_t>(a)] += shift[static_cast<std::size_t>(a)];
    PatchSamples s = gather(model, volume, mask, h);
    if (s.y.size() < 16) return false;
    ++recentred;
    home = h;
    samples = std::move(s);
    for (int a = 0; a < p; ++a) delta[a] -= static_cast<double>(shift[static_cast<std::size_t>(a)]);
    current = evaluate(delta);
    jac.resize(static_cast<Eigen::Index>(samples.y.size()), np);
    jacobian();
    lambda = 1e-3;
    return true;
  };
  // Across 2D slices the residual ripples (a gradient echo's phase turns fast with the object's offset
  // from a slice): at a minimum, the slice axis is scanned over +-1 slice for a lower one (twice at most).
  int scans = p == 3 && !model.acquisition().is_3d ? 2 : 0;
  auto scan_slices = [&] {
    if (scans == 0) return false;
    --scans;
    Eigen::VectorXd best_d = delta;
    double best_rss = current.rss;
    for (double dz = -1.0; dz <= 1.0 + 1e-9; dz += 0.125) {
      Eigen::VectorXd d = delta;
      d[2] += dz;
      const Evaluation e = evaluate(d);
      if (e.rss < best_rss) best_rss = e.rss, best_d = d;
    }
    if (best_d == delta) return false;
    delta = best_d;
    current = evaluate(delta);
    jacobian();
    lambda = 1e-3;
    return true;
  };
  for (fit.iterations = 0; fit.iterations < options.max_iterations;) {
    ++fit.iterations;
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    Eigen::MatrixXd damped = jtj;
    damped.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
    const Eigen::VectorXd step = damped.ldlt().solve(-jac.transpose() * current.r);
    Eigen::VectorXd trial = delta;
    for (int a = 0; a < np; ++a) trial[a] += std::clamp(step[a], -1.0, 1.0);
    const Evaluation next = evaluate(trial);
    if (next.rss < current.rss) {
      const double moved = (trial - delta).cwiseAbs().maxCoeff();
      delta = trial;
      current = next;
      lambda = std::max(1e-7, lambda * 0.3);
      if (moved < 1e-3) {
        if (recentre() || scan_slices()) continue;
        fit.converged = true;
        break;
      }
      jacobian();
    } else {
      lambda *= 4.0;
      if (lambda > 1e6) {  // no step lowers the residual: a minimum within the step's resolution
        if (recentre() || scan_slices()) continue;
        fit.converged = true;
        break;
      }
    }
  }
  // A position that ran off its patch is no fit of this candidate.
  const std::array<std::size_t, 3>& pd = model.patch_dims();
  for (int a = 0; a < p; ++a)
    if (std::abs(delta[a]) > 0.25 * static_cast<double>(pd[static_cast<std::size_t>(a)])) return fit;

  fit.valid = true;
  fit.voxels = samples.y.size();
  fit.medium_level = current.scale;
  const double n = static_cast<double>(samples.y.size());
  fit.explained = explained_of(samples, current);
  fit.residual = current.scale > 0.0 ? std::sqrt(current.rss / n) / current.scale : std::numeric_limits<double>::infinity();
  Eigen::Vector3d index(static_cast<double>(home[0]), static_cast<double>(home[1]), static_cast<double>(home[2]));
  for (int a = 0; a < p; ++a) index[a] += delta[a];
  for (int a = 0; a < motion_axes; ++a) fit.motion_vox[a] = delta[p + a];
  fit.position_patient_m = g.index_to_patient(index);
  // Covariance of the fitted index offsets, then in patient axes.
  const double sigma2 = current.rss / std::max(1.0, n - np - 1.0);
  const Eigen::MatrixXd cov_index = sigma2 * (jac.transpose() * jac).ldlt().solve(Eigen::MatrixXd::Identity(np, np));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int a = 0; a < p; ++a)
    for (int b = 0; b < p; ++b)
      cov += cov_index(a, b) * g.spacing_m[a] * g.spacing_m[b] * g.direction.col(a) * g.direction.col(b).transpose();
  if (p == 2) {
    const ArtifactAcquisition& acq = model.acquisition();
    fit.position_patient_m += acq.slice_offset_m * g.slice_normal();
    const double thickness = acq.slice_thickness_m > 0.0 ? acq.slice_thickness_m : g.spacing_m[2];
    if (!acq.slice_offset_known) cov += thickness * thickness / 12.0 * g.slice_normal() * g.slice_normal().transpose();
  }
  fit.uncertainty_m = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  return fit;
}

std::vector<mri::CapsuleDetection> localize_by_model(const mri::CapsuleLocalizer& segmentation, const ArtifactModel& model,
                                                     const Volume<float>& volume, const Volume<std::uint8_t>* mask,
                                                     const ModelLocalizeOptions& options) {
  std::vector<mri::CapsuleDetection> objects = segmentation.localize(volume);
  // Candidates by how well the object's artifact matches them on whole voxels (one prediction for
  // all): the fits go to the likeliest first.
  std::vector<double> m0;
  model.predict(Eigen::Vector3d::Zero(), m0);
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < objects.size(); ++i)
    order.emplace_back(coarse_explained(model, volume, mask, objects[i].centroid_patient_m + segmentation.position_bias(), m0), i);
  // When no segmented object even roughly matches the artifact, the segmentation has missed it: a
  // noiseless frame defeats the EM fit (no object at all), and at SNR 400 and more the void merges
  // with a large region whose centroid lies far from it. Where the volume looks most like the
  // artifact is then a candidate too (reported only when its fit is the object: it was not segmented).
  const std::size_t segmented = objects.size();
  const double best_coarse = order.empty() ? -std::numeric_limits<double>::infinity()
                                           : std::max_element(order.begin(), order.end())->first;
  if (!(best_coarse >= options.fit.min_explained))
    for (const Eigen::Vector3d& p : template_peaks(model, volume, mask, 4)) {
      mri::CapsuleDetection d;
      d.centroid_patient_m = p - segmentation.position_bias();  // the fits add the bias back
      d.object_class = "anatomy";
      d.score = -1.0;
      order.emplace_back(coarse_explained(model, volume, mask, p, m0), objects.size());
      objects.push_back(std::move(d));
    }
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<bool> from_peaks;
  {
    std::vector<mri::CapsuleDetection> sorted;
    for (const auto& [coarse, i] : order) {
      sorted.push_back(objects[i]);
      from_peaks.push_back(i >= segmented);
    }
    objects = std::move(sorted);
  }
  const VolumeGeometry& g = volume.geometry();
  // Fits within this of a better one are the same object (a voxel's diagonal).
  const double same_m = g.spacing_m.norm();
  std::vector<mri::CapsuleDetection> found, others;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    mri::CapsuleDetection d = objects[i];
    d.method = "model";
    const bool svm_capsule = d.object_class == "capsule";
    if (i >= options.max_candidates) {
      if (from_peaks[i]) continue;
      d.object_class = d.touches_border ? "background" : "anatomy";
      d.score = -options.fit.min_explained;
      others.push_back(std::move(d));
      continue;
    }
    // The segmentation's raw centroid: the model places the object itself, no bias to take off.
    const ArtifactFit f = fit_artifact(model, volume, d.centroid_patient_m + segmentation.position_bias(), mask, options.fit);
    d.score = (f.valid ? f.explained : 0.0) - options.fit.min_explained;
    const bool capsule = f.valid && f.medium_level > 0.0 && d.score > 0.0;
    if (f.valid) {
      d.fit = mri::CapsuleDetection::Fit{f.uncertainty_m, f.residual, f.explained, f.iterations, model.moment_A_m2()};
    }
    if (!capsule) {
      if (from_peaks[i]) continue;
      if (svm_capsule || d.score > 0.0) d.object_class = d.touches_border ? "background" : "anatomy";
      d.score = std::min(d.score, -1e-9);
      others.push_back(std::move(d));
      continue;
    }
    d.object_class = "capsule";
    d.centroid_patient_m = f.position_patient_m;
    if (options.background_Hz) {
      const ArtifactAcquisition& a = model.acquisition();
      const int r = a.read_axis;
      // Where the artifact's spins are: in a single slice, the slice's face nearest the object.
      Eigen::Vector3d at = f.position_patient_m;
      if (model.observable_axes() == 2) {
        const double s = (at - g.origin_m).dot(g.slice_normal()), half = 0.5 * (a.slice_thickness_m > 0.0 ? a.slice_thickness_m : g.spacing_m[2]);
        at -= (s - std::clamp(s, -half, half)) * g.slice_normal();
      }
      const double px = options.background_Hz(at) / a.bandwidth_Hz_per_px;
      d.centroid_patient_m -= px * g.spacing_m[r] * (a.read_sign < 0 ? -1.0 : 1.0) * g.direction.col(r);
    }
    bool merged = false;
    for (mri::CapsuleDetection& e : found)
      if ((e.centroid_patient_m - d.centroid_patient_m).norm() < same_m) {
        e.volume_m3 += d.volume_m3;  // the artifact's segmented parts together
        if (d.score > e.score) {
          d.volume_m3 = e.volume_m3;
          e = d;
        }
        merged = true;
        break;
      }
    if (!merged) found.push_back(std::move(d));
  }
  found.insert(found.end(), std::make_move_iterator(others.begin()), std::make_move_iterator(others.end()));
  return found;
}

std::vector<mri::CapsuleDetection> localize_by_model_and_moment(const mri::CapsuleLocalizer& segmentation,
                                                                const MagneticObject& object, const Material& medium,
                                                                const ArtifactAcquisition& acquisition,
                                                                const Volume<float>& volume, const std::vector<double>& scales,
                                                                const ModelLocalizeOptions& options) {
  if (scales.empty()) throw Error(ErrorCode::kInvalidInput, "moment search: no scales");
  const VolumeGeometry& g = volume.geometry();
  // Each fitted capsule with the reach of its model's artifact (a quarter of its patch in plane):
  // a weaker fit within a better one's reach is a lobe of the same artifact under a smaller moment.
  std::vector<std::pair<mri::CapsuleDetection, double>> fitted;
  std::vector<mri::CapsuleDetection> first_others;
  for (std::size_t s = 0; s < scales.size(); ++s) {
    MagneticObject scaled = object;
    scaled.material.ms_A_per_m *= scales[s];
    scaled.material.chi *= scales[s];
    const ArtifactModel model(scaled, medium, acquisition, g);
    const double reach_m = 0.25 * static_cast<double>(std::min(model.patch_dims()[0], model.patch_dims()[1])) *
                           std::min(g.spacing_m[0], g.spacing_m[1]);
    for (mri::CapsuleDetection& d : localize_by_model(segmentation, model, volume, nullptr, options)) {
      if (d.object_class == "capsule") fitted.emplace_back(std::move(d), reach_m);
      else if (s == 0) first_others.push_back(std::move(d));
    }
  }
  std::stable_sort(fitted.begin(), fitted.end(), [](const auto& a, const auto& b) { return a.first.score > b.first.score; });
  std::vector<mri::CapsuleDetection> capsules;
  std::vector<double> reach;
  for (auto& [d, r] : fitted) {
    bool within = false;
    for (std::size_t k = 0; k < capsules.size(); ++k)
      within = within || (capsules[k].centroid_patient_m - d.centroid_patient_m).norm() < reach[k];
    if (within) continue;
    capsules.push_back(std::move(d));
    reach.push_back(r);
  }
  // An object within a capsule's reach is a part of its artifact, not listed again.
  const std::size_t found = capsules.size();
  for (mri::CapsuleDetection& o : first_others) {
    bool taken = false;
    for (std::size_t k = 0; k < found; ++k) taken = taken || (capsules[k].centroid_patient_m - o.centroid_patient_m).norm() < reach[k];
    if (!taken) capsules.push_back(std::move(o));
  }
  return capsules;
}

}  // namespace mrnav::sim
