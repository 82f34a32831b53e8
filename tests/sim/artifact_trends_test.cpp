// The thesis' trends on images (ch. 6.3, figs. 6.14-6.17; PHYSICS.md "How the
// field becomes an image artifact"), on small exact-engine scans: readout
// misregistration x' = x + dB/Gx, GRE voids far larger than SE voids, voids
// growing with TE and with sphere size, artifact volumes orders of magnitude
// above the object volume, and the ghost level of the spin lattice.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/constants.hpp"
#include "core/units.hpp"
#include "mri/cartesian_recon.hpp"
#include "mri/kspace_trajectory.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/scan.hpp"

namespace mrnav::sim {
namespace {

mri::SequenceParams small_params(double te_s, double tr_s) {
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kAxial;
  p.encoding.matrix = {48, 48, 1};
  p.encoding.fov_m = {0.072, 0.072, 0.003};  // 1.5 mm pixels
  p.encoding.slice_thickness_m = 0.003;
  p.te_s = te_s;
  p.tr_s = tr_s;
  p.bandwidth_Hz_per_px = 260.0;
  // Hard pulses over a 3 mm slab of spins: a thin-slab projection. The trends are those of
  // slice-selective scans, at a fraction of the spins (a sinc SE needs ~30 spins through the slice
  // to resolve its crushers, sim/spin_sampler.hpp).
  // 100 us pulses (180 deg: B1 = 5 kHz) excite and refocus the off-resonance around the sphere as
  // broadly as a 2 ms sinc's bandwidth; a 2 ms hard pulse would itself carve a frequency void.
  p.rf_shape = mri::RfShape::kHard;
  p.rf_duration_s = 1e-4;
  p.refocus_duration_s = 1e-4;
  return p;
}

Scene sphere_in_water(double radius_m, double mu0_ms_T) {
  Scene s;
  s.susceptibility_field = false;  // the object's field alone: the trends are about it
  Body water;
  water.shape.kind = Shape::Kind::kBox;
  water.shape.size_m = {0.066, 0.066, 0.03};
  water.material = find_material("water", "test");
  water.material.t2star_s = water.material.t2_s;  // no T2' spread: voids are the object's alone
  s.bodies = {water};
  MagneticObject o;
  o.shape.kind = Shape::Kind::kSphere;
  o.shape.radius_m = radius_m;
  o.material = find_material("chrome_steel", "test");
  o.material.ms_A_per_m = mu0_ms_T / kMu0_T_m_per_A;
  s.objects = {o};
  return s;
}

// Voxels inside the water whose magnitude is below half the undisturbed level, times the voxel volume.
double void_volume_m3(const Volume<float>& image, double undisturbed) {
  const auto& g = image.geometry();
  std::size_t n = 0;
  for (std::size_t j = 0; j < g.dims[1]; ++j)
    for (std::size_t i = 0; i < g.dims[0]; ++i) {
      const Eigen::Vector3d p = g.index_to_patient(Eigen::Vector3d(i, j, 0));
      if (std::max(std::abs(p.x()), std::abs(p.y())) > 0.030) continue;  // 3 mm inside the box edges
      n += image(i, j, 0) < 0.5 * undisturbed;
    }
  return static_cast<double>(n) * g.spacing_m.prod();
}

struct Scanned {
  Volume<float> magnitude;
  double undisturbed = 0.0;
};

Scanned scan(const Scene& scene, const mri::BuiltSequence& built) {
  SpinSampling sampling;
  sampling.jitter = 0.0;  // ideal spoiling below: no spoiler moment to alias on the lattice
  sampling.slab_factor = 1.0;
  CompileOptions compile;
  compile.ideal_spoiling = true;
  const ScanResult r = run_scan(scene, built.sequence, built.encoding, sampling, {}, compile);
  Scanned s{r.image.magnitude(), 0.0};
  // The undisturbed level: the same scan without the object, at the object's position.
  Scene empty = scene;
  empty.objects.clear();
  const Volume<float> ref = run_scan(empty, built.sequence, built.encoding, sampling, {}, compile).image.magnitude();
  s.undisturbed = ref(24, 24, 0);
  return s;
}

TEST(ArtifactTrends, ReadoutShiftIsDbOverGx) {
  // A small cluster of spins with a uniform offset dB appears shifted by gamma_bar dB / BW_px pixels
  // along +read (README convention 7 of the JEMRIS data: x' = x + dB / G_read, G_read > 0).
  const mri::BuiltSequence built = mri::build_gre(small_params(0.005, 0.02));
  for (double shift_px : {-3.0, 0.0, 2.0, 5.0}) {
    const double db = shift_px * built.bandwidth_Hz_per_px / kGammaBarProton_Hz_per_T;
    SpinSet spins;
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c)
          spins.push_back(0.003 + a * 2e-4, -0.006 + b * 2e-4, c * 2e-4, 1.0, 1.0, 0.1, 0.1, db);
    const mri::RawData raw = simulate(built.sequence, spins);
    const Volume<float> img =
        mri::reconstruct_cartesian(raw, mri::kspace_trajectory(built.sequence), built.encoding).magnitude();
    // Peak position by the centroid of the 5x5 neighbourhood of the maximum.
    const auto it = std::max_element(img.voxels().begin(), img.voxels().end());
    const std::size_t idx = static_cast<std::size_t>(it - img.voxels().begin());
    const long pi = static_cast<long>(idx % 48), pj = static_cast<long>(idx / 48);
    double sx = 0, sy = 0, sw = 0;
    for (long j = pj - 2; j <= pj + 2; ++j)
      for (long i = pi - 2; i <= pi + 2; ++i) {
        const double w = img(static_cast<std::size_t>(i), static_cast<std::size_t>(j), 0);
        sx += w * i;
        sy += w * j;
        sw += w;
      }
    const Eigen::Vector3d p = img.geometry().index_to_patient(Eigen::Vector3d(sx / sw, sy / sw, 0));
    const double px = built.encoding.fov_m[0] / 48;
    // 0.15 px: the centroid of a sinc-blurred point between pixels.
    EXPECT_NEAR((p.x() - 0.003) / px, shift_px, 0.15) << "dB shift " << shift_px;
    EXPECT_NEAR((p.y() + 0.006) / px, 0.0, 0.15) << "no shift along phase encoding";
  }
}

TEST(ArtifactTrends, GreVoidsExceedSeVoidsGrowWithTeAndSizeAndDwarfTheObject) {
  const double mu0_ms = 0.3;  // a weakly magnetic sphere keeps the voids inside the 66 mm box
  const mri::BuiltSequence se = mri::build_spin_echo(small_params(0.015, 0.3));
  const mri::BuiltSequence gre5 = mri::build_gre(small_params(0.005, 0.03));
  const mri::BuiltSequence gre15 = mri::build_gre(small_params(0.015, 0.03));
  const Scene small = sphere_in_water(0.5e-3, mu0_ms), large = sphere_in_water(0.75e-3, mu0_ms);
  const Scanned g5 = scan(small, gre5), g15 = scan(small, gre15), s15 = scan(small, se), g15l = scan(large, gre15);
  const double v_g5 = void_volume_m3(g5.magnitude, g5.undisturbed);
  const double v_g15 = void_volume_m3(g15.magnitude, g15.undisturbed);
  const double v_s15 = void_volume_m3(s15.magnitude, s15.undisturbed);
  const double v_g15l = void_volume_m3(g15l.magnitude, g15l.undisturbed);
  const double v_obj = small.objects[0].shape.volume_m3();
  std::printf("void volume [mm^3] GRE TE 5: %.1f, GRE TE 15: %.1f, SE TE 15: %.1f, GRE TE 15 large: %.1f; object %.3f\n",
              v_g5 * 1e9, v_g15 * 1e9, v_s15 * 1e9, v_g15l * 1e9, v_obj * 1e9);
  EXPECT_GT(v_g15, 2.5 * v_s15);   // GRE much larger than SE at the same TE (thesis fig. 6.16)
  EXPECT_GT(v_g15, 1.4 * v_g5);    // longer TE, larger void (fig. 6.15)
  EXPECT_GT(v_g15l, 1.5 * v_g15);  // larger sphere, larger void (fig. 6.14)
  EXPECT_GT(v_g15, 100.0 * v_obj); // orders of magnitude above the object (the slice holds a 3 mm cut)
}

}  // namespace
}  // namespace mrnav::sim

namespace mrnav::sim {
namespace {

// Mean magnitude outside the phantom along phase encoding (rows beyond the box), relative to inside.
double ghost_level(const Volume<float>& img) {
  const auto& g = img.geometry();
  double in = 0, out = 0;
  std::size_t n_in = 0, n_out = 0;
  for (std::size_t j = 0; j < g.dims[1]; ++j)
    for (std::size_t i = 0; i < g.dims[0]; ++i) {
      const Eigen::Vector3d p = g.index_to_patient(Eigen::Vector3d(i, j, 0));
      if (std::abs(p.x()) > 0.015) continue;  // columns well inside the box
      if (std::abs(p.y()) < 0.012) {
        in += img(i, j, 0);
        ++n_in;
      } else if (std::abs(p.y()) > 0.027) {  // 6 px beyond the 18 mm half-width: past the Gibbs ringing
        out += img(i, j, 0);
        ++n_out;
      }
    }
  return (out / n_out) / (in / n_in);
}

TEST(SpinLattice, GhostLevelFromTooFewSpinsIsMeasuredAndBounded) {
  // A 36 mm water box in a 72 mm FOV, RF- and gradient-spoiled GRE (TR 10 ms: T2 = 80 ms leaves
  // coherences over many TRs). A regular lattice aliases the spoiler into coherent phase-encoding
  // ghosts (PHYSICS.md; JEMRIS's own reference shows ~0.08 outside/inside). Full jitter turns them
  // into incoherent spin noise, larger with 2 x 2 spins per voxel, falling as 1/sqrt(spins).
  // Ideal spoiling (the scan default for GRE) removes the cause.
  Scene scene;
  scene.susceptibility_field = false;
  Body water;
  water.shape.kind = Shape::Kind::kBox;
  water.shape.size_m = {0.036, 0.036, 0.03};
  water.material = find_material("water", "test");
  water.material.t2star_s = water.material.t2_s;
  scene.bodies = {water};
  mri::SequenceParams p = small_params(0.004, 0.01);
  const mri::BuiltSequence gre = mri::build_gre(p);
  auto level = [&](double jitter, bool ideal, int per_voxel = 2) {
    SpinSampling sampling;
    sampling.per_voxel_inplane = per_voxel;
    sampling.jitter = jitter;
    sampling.slab_factor = 1.0;
    CompileOptions compile;
    compile.ideal_spoiling = ideal;
    return ghost_level(run_scan(scene, gre.sequence, gre.encoding, sampling, {}, compile).image.magnitude());
  };
  const double lattice = level(0.0, false), jittered = level(1.0, false), jittered4 = level(1.0, false, 4);
  const double ideal = level(0.0, true);
  std::printf("ghost level outside/inside: regular lattice %.4f, jittered 2x2 %.4f, jittered 4x4 %.4f, ideal "
              "spoiling %.4f\n", lattice, jittered, jittered4, ideal);
  // What remains with ideal spoiling is the Gibbs ringing of 48 lines 6-18 px from the edge
  // (mean |sinc tail| ~ 1 / (pi^2 n) ~ 1-2 %), not ghosts.
  EXPECT_LT(ideal, 0.03);
  EXPECT_GT(lattice, ideal);
  EXPECT_LT(lattice, 0.12);               // the coherent ghosts at JEMRIS's level
  EXPECT_LT(jittered4, 0.65 * jittered);  // spin noise: 4x the spins, about half the level
}

}  // namespace
}  // namespace mrnav::sim
