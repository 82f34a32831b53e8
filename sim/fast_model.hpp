#pragma once
// The fast susceptibility-artifact model (PHYSICS.md "Fast artifact model"):
// for Cartesian spin-warp GRE, SE, SSFSE and bSSFP (2D and 3D GRE and bSSFP,
// 2D SE and SSFSE), every sub-voxel spin carries the transverse magnetisation
// of its tissue at the echo (spoiled GRE: Ernst; SE: the SE closed form; both
// times exp(-TE/T2); SSFSE: each k-space line its own echo of the CPMG train,
// sim/echo_train.hpp; bSSFP: the balanced steady state at the spin's own
// off-resonance, sim/balanced_ssfp.hpp, so the bands near an object appear),
// the phase exp(-i 2 pi f TE) for gradient echoes (none for spin echoes at the
// echo), f = gamma_bar dBz plus the sampler's Lorentzian T2' spread, so T2*
// and the intravoxel dephasing near an object come from the spins themselves.
// It is deposited at its misregistered place u_read + f / (gamma_bar G_read),
// for slice-selective 2D with the weight of the played pulse's slice profile at
// u_slice + f / (gamma_bar G_slice) (GRE, SE and bSSFP: the steady state with
// the flip and refocusing the spin sees there; SSFSE: an ideal rectangular
// profile), with the band-limited response of the N acquired samples per axis
// (sim/band_limited_grid.hpp). Not modelled: relaxation and motion during the
// readout, the slice profile of SSFSE's pulses, the transient before the
// steady state, EPI and non-Cartesian sequences.
//
// FastScanner caches the image of the scene without its objects (computed
// once) and per frame re-simulates only the spins where the objects' field
// exceeds `region_cutoff_px` of a pixel bandwidth and of 1/TE (subtract their tissue
// contribution, add their contribution in the object's field, or remove them
// where they lie inside an object).

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mri/cartesian_recon.hpp"
#include "mri/encoding.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/band_limited_grid.hpp"
#include "sim/echo_train.hpp"
#include "sim/field_model.hpp"
#include "sim/scene.hpp"
#include "sim/spin_sampler.hpp"

namespace mrnav::sim {

class RfTable;

struct FastSequence {
  enum class Kind { kGradientEcho, kSpinEcho, kFastSpinEcho, kBalancedSsfp };
  Kind kind = Kind::kGradientEcho;
  mri::Encoding encoding;
  double te_s = 0.0, tr_s = 0.0, flip_rad = 0.0;  // SSFSE: TE of the k-space centre line
  double excitation_phase_rad = 0.0;
  double refocus_flip_rad = 0.0, refocus_phase_rad = 0.0;  // SE, SSFSE
  double echo_spacing_s = 0.0;                               // SSFSE
  bool phase_cycled = false;  // bSSFP: 0/pi RF phase alternation, the ADC following
  double bandwidth_Hz_per_px = 0.0;
  bool slice_selective = false;         // 2D: the excitation plays under a slice gradient
  double slice_gradient_Hz_per_m = 0.0;  // gamma_bar G_slice during the excitation, along +slice
  // Non-selective (hard) pulses: a constant B1 over the pulse, so their off-resonance response is an
  // exact rotation (spins far off resonance near an object are barely excited or refocused).
  struct HardPulse {
    std::complex<double> b1_Hz;  // amplitude and phase
    double duration_s = 0.0;
  };
  std::optional<HardPulse> hard_excitation, hard_refocusing;
  // 2D GRE, SE and bSSFP: the slice-selective pulses as played (shaped, under their slice gradients), as
  // their rotation over the off-resonance df = gamma_bar G_slice u_slice + f a spin sees, the precession
  // of the pulse's duration taken off (the slice refocusing lobe and the echo undo it); so each spin
  // gets the flip and refocusing of its place in the slice profile. Null: the ideal rectangular profile
  // (SSFSE), or no slice selection. `profile_phase` turns the echo of the slice centre to +i.
  std::shared_ptr<const RfTable> excitation_profile, refocusing_profile;
  double refocus_slice_gradient_Hz_per_m = 0.0;
  std::complex<double> profile_phase{1.0, 0.0};
  // Time of each k-space line's echo from the sequence start, by line + phase lines * partition
  // (from the ADC blocks' LIN/PAR labels): the k-space order, for objects moving during the scan.
  std::vector<double> line_time_s;
  std::vector<std::size_t> line_echo;  // SSFSE: the echo of the train (0 = first) each line is read in
  double read_gradient_Hz_per_m() const;  // gamma_bar G_read = BW_px N / FOV_read
};

// The SSFSE echo train a spin `f_Hz` off resonance sees: hard pulses as exact rotations at f, other
// pulses as ideal rotations by their nominal flip and phase (their off-resonance response is the
// slice profile).
EchoTrain echo_train(const FastSequence& seq, double f_Hz);

// The fast model's view of a builder's sequence ("gre", "se", "ssfse", "bssfp"); throws kInvalidInput naming the
// reason when the model cannot represent it (e.g. "fast model: ssfse is not modelled (...)").
FastSequence fast_sequence(const std::string& name, const mri::BuiltSequence& built);
// The reason a sequence name cannot be imaged by the fast model; empty when it can.
std::string fast_model_unsupported_reason(const std::string& name);

// Steady-state transverse magnetisation at the echo (before the off-resonance phase), for M0 = 1
// (SSFSE: the k-space centre line's echo with ideal pulses; bSSFP: on resonance).
double steady_state_signal(const FastSequence& seq, double t1_s, double t2_s);
// The same for a spin `f_Hz` off resonance, with the hard pulses' exact rotations (equal to
// i * steady_state_signal on resonance, and for slice-selective sequences at any f), before the
// phase exp(-i 2 pi f TE) a gradient echo adds. bSSFP: the balanced steady state at f, its phase at
// TE included, for any pulse. SSFSE: the k-space centre line's echo of echo_train(seq, f).
std::complex<double> echo_magnetisation(const FastSequence& seq, double t1_s, double t2_s, double f_Hz);

// 2D GRE, SE and bSSFP with FastSequence::excitation_profile: the echo of a spin `u_slice_m` from the
// slice centre and `f_Hz` off resonance, with the flip (and refocusing) it sees there in the ideally
// spoiled (bSSFP: balanced) steady state, before a spoiled gradient echo's exp(-i 2 pi f TE) (bSSFP:
// its phase at TE included); +i at the slice centre on resonance.
std::complex<double> profiled_echo(const FastSequence& seq, double t1_s, double t2_s, double u_slice_m, double f_Hz);

struct FastOptions {
  GridOptions grid;
  // Re-simulate the spins where gamma_bar |dB_objects| exceeds this fraction of the pixel bandwidth
  // (readout shift) and, for GRE, of 1/TE (a cycle of phase at the echo); 0: every spin.
  double region_cutoff_px = 0.05;
  // Objects other than spheres (dipole sums, closed forms with special functions): their field in
  // their own frame tabulated once (dipole exact plus the trilinearly interpolated near-field rest).
  // Off by default: 3.7x faster frames for a capsule, but NRMSE against the exact engine 2 % -> 4.5-7 %.
  bool field_table = false;
  // One object in a uniform medium: its contribution (the re-simulated region less its tissue) is the
  // same wherever it is, shifted. With this on, the region is simulated once and later frames add it
  // shifted by the object's displacement along read and phase (a linear phase in k-space: a frame
  // costs one reconstruction). Re-simulated when its offset along the slice axis changes by more than
  // `kernel_slice_tolerance_m`: neither a 2D slice profile nor a 3D slab (which truncates the region)
  // is shift-invariant. Exact for shifts by whole voxels in a uniform medium (the sub-voxel T2'
  // spread is keyed by place in the voxel); between them it differs from the re-simulated region by
  // the model's own lattice sampling. Wrong where the surroundings differ (walls or other tissue
  // within the region): off by default.
  bool translation_kernel = false;
  double kernel_slice_tolerance_m = 0.25e-3;
};

class ObjectFieldTable;

class FastScanner {
 public:
  FastScanner(const Scene& scene, const FastSequence& sequence, const SpinSampling& sampling,
              const FastOptions& options = {});

  void set_object_center(std::size_t index, const Eigen::Vector3d& center_m);
  // The image with the objects where they are now: cached tissue plus the re-simulated region.
  mri::Image image();
  // The image of objects moving during the acquisition: the lines are split by acquisition time into
  // `segments` equal windows, each imaged (tissue cache + region) with the objects at
  // `centers(t_mid)` of its window, and each line taken from its window's k-space. The approximation:
  // positions piecewise constant per window (segments = lines: per line, exact for that model).
  // Leaves the objects at the last window's position.
  mri::Image image_during(const std::function<std::vector<Eigen::Vector3d>(double t_s)>& centers,
                          std::size_t segments);
  // Every spin recomputed in the full field (no cache, no region cut-off): the reference for both.
  mri::Image full_image();
  mri::Image tissue_image() const { return grid_image(tissue_k_); }
  // The 1D projection a readout along image axis `axis` (0 read, 1 phase, 2 partition in 3D) gives with
  // the objects where they are now: no phase encoding, the readout's own misregistration along that axis
  // (same pixel bandwidth and FOV), the same steady state, slice profile and voxel response; samples at
  // the image's voxel positions along that axis, divided like the image (one voxel -> its value).
  // Every spin is recomputed (no cache). Along read it equals the image summed over the other axes.
  std::vector<std::complex<double>> projection(int axis);
  // The same from the cached object-free projection along `axis` (made on the first call) plus the
  // re-simulated region around the objects (region_cutoff_px, as image() does): what a train of
  // projections costs per projection. SSFSE is not projected this way (kInvalidInput).
  std::vector<std::complex<double>> projection_now(int axis);

  struct FrameStats {
    std::size_t region_spins = 0;   // spins re-simulated in the last image()
    std::size_t removed_spins = 0;  // of them, inside an object
    bool translated = false;        // the frame is the shifted translation kernel
    double wall_s = 0.0;
  };
  const FrameStats& last_frame() const { return stats_; }
  // Wall time of the construction: field, spins (sampling and sorting), simulate (tissue deposits),
  // reconstruct (its FFT).
  const std::vector<std::pair<std::string, double>>& setup_wall_s() const { return setup_wall_s_; }
  std::size_t spin_count() const { return amplitude_.size(); }
  double spins_per_voxel() const { return spins_per_voxel_; }
  double region_radius_m(std::size_t object) const;
  double region_cutoff_Hz() const;

 private:
  // Where spins are deposited: one grid per echo-train class (SSFSE: spins of one T1/T2, whose lines
  // are weighted by that class's echoes when the k-space is taken; one grid for the other sequences),
  // and for SSFSE spins so far off resonance that the hard pulses' response differs from the class's,
  // their k-space summed directly with their own echoes.
  struct Deposits {
    std::vector<BandLimitedGrid> grids;
    std::vector<std::complex<double>> direct_k;
    void absorb(Deposits& other);
  };
  void deposit(std::size_t spin, double f_Hz, double sign) { deposit(deposits_, spin, f_Hz, sign); }
  // `placed_m` moves where the spin is deposited (read, phase, slice), not where it is.
  void deposit(Deposits& into, std::size_t spin, double f_Hz, double sign,
               const Eigen::Vector3d& placed_m = Eigen::Vector3d::Zero()) const;
  // The magnetisation spin i contributes at f (SSFSE: its class's echoes are applied per line later).
  // Slice-selective without a profile table: whether a spin at u_slice, f off resonance, lies outside the
  // ideal rectangular slice.
  bool outside_ideal_slice(double u_slice, double f_Hz) const;
  // `u_slice` is where it is deposited along the slice (its place in the profile).
  std::complex<double> echo_value(std::size_t spin, double f_Hz, double u_slice) const;
  void deposit_direct(Deposits& into, const Eigen::Vector3d& u, double m0, double t1_s, double t2_s, double f_Hz) const;
  std::vector<std::complex<double>> take_kspace(Deposits& from) const;
  Deposits make_deposits() const;
  // Runs work(deposits, begin, end) on two halves of [0, n) in two threads, each into its own
  // deposits, and gathers the second into deposits_ (the machine has 2 cores).
  void deposit_parallel(std::size_t n, const std::function<void(Deposits&, std::size_t, std::size_t)>& work);
  std::vector<std::complex<double>> kspace_now();  // tissue + re-simulated region (or the shifted kernel)
  std::vector<std::complex<double>> kspace_region();
  // The spins of the spatial index's cells within each object's region radius.
  std::vector<std::size_t> region_candidates() const;
  // The objects' field [Hz] at each candidate spin, the objects moved by -offset_m (patient); NaN
  // inside an object. In parallel: it is the region's costly part.
  std::vector<float> region_field_Hz(const std::vector<std::size_t>& candidates, const Eigen::Vector3d& offset_m) const;
  // Deposits, for each candidate spin where the objects' field exceeds the cut-off (or inside an object),
  // `sign` x its change: out with its tissue contribution, in with it in the field of the objects moved
  // by -offset_m (patient), deposited at its place + placed_m (read, phase, slice).
  void deposit_object_change(const std::vector<std::size_t>& candidates, const Eigen::Vector3d& offset_m,
                             const Eigen::Vector3d& placed_m, double sign);
  // The translation kernel's corrections for the object at u, moved by d from where the kernel was made:
  // `here`, the spins of the region's cells where the scene differs from the scene at p - d, and
  // `carried`, the spins the shift by d carries into those cells.
  void changed_cells(const Eigen::Vector3d& u, const Eigen::Vector3d& d, std::vector<std::size_t>& here,
                     std::vector<std::size_t>& carried) const;
  // The spatial index's cell along axis a of position u_m (beyond the grid: its edge cells).
  long cell_along(int a, double u_m) const;
  std::vector<std::complex<double>> kspace_translated();
  // The kernel's object contribution moved by d (in plane: read, phase) to u and corrected there, for
  // the object at u; the object itself may be `beyond` further (read, phase, slice).
  std::vector<std::complex<double>> moved_kernel(const Eigen::Vector3d& u, const Eigen::Vector3d& d,
                                                 const Eigen::Vector3d& beyond);
  double object_dbz_T(const Eigen::Vector3d& p) const;
  mri::Image grid_image(const std::vector<std::complex<double>>& k) const;
  // A readout along image axis `axis` without phase encoding: the 1D grid it deposits into (made once
  // per axis: its kernel table and deapodisation cost more than a projection's deposits), and a spin's
  // value there at off-resonance f (its place in the slice profile, SSFSE's centre echo).
  struct ProjectionGrid {
    BandLimitedGrid grid;
    double g_Hz_per_m = 0.0;  // the read gradient
    // A spin at `u_axis` along the axis, `f_Hz` off resonance: deposited at its misregistered place.
    void deposit(double u_axis, double f_Hz, const std::complex<double>& value);
    std::vector<std::complex<double>> samples();  // the readout of the deposits; leaves the grid empty
  };
  ProjectionGrid& projection_grid(int axis);
  std::complex<double> projected_value(std::size_t spin, double f_Hz) const;
  std::array<std::optional<ProjectionGrid>, 3> projection_grids_;
  std::array<std::optional<std::vector<std::complex<double>>>, 3> tissue_projection_;  // per axis, object-free
  std::vector<std::complex<double>> tissue_value_;  // per spin, its projected value without the objects

  Scene scene_;  // its objects move with set_object_center
  FastSequence seq_;
  FastOptions opt_;
  FieldModel objects_field_;  // the objects alone (no body susceptibility)
  std::vector<std::shared_ptr<ObjectFieldTable>> tables_;  // per object, or null
  std::vector<std::shared_ptr<FieldModel>> single_fields_;  // per object not tabulated
  Deposits deposits_;
  std::unique_ptr<Deposits> deposits2_;  // the second thread's
  // SSFSE echo-train classes: each spin's class, and per class its echo at every k-space line.
  std::vector<std::uint8_t> class_of_;
  std::vector<std::vector<std::complex<double>>> class_line_echo_;
  double direct_above_Hz_ = std::numeric_limits<double>::infinity();  // SSFSE with hard pulses: |f| beyond which a spin is summed directly
  Eigen::Vector3d axis_[3];
  // Spins (structure of arrays): position relative to the encoding centre along read, phase, slice;
  // off-resonance without the objects (background field + T2' spread); steady-state amplitude.
  std::vector<float> u_[3], f_base_Hz_, amplitude_, m0_, t1_s_, t2_s_;
  double spins_per_voxel_ = 1.0;
  // Spatial index: spins sorted by cell of `cell_m_` along each axis.
  std::array<long, 3> cells_{1, 1, 1};
  std::array<double, 3> cell_m_{1, 1, 1}, lo_m_{0, 0, 0};
  std::vector<std::size_t> cell_start_;
  // Per cell (translation kernel only): the one tissue filling it (index of its PD/T1/T2), or -1 (mixed
  // or not full), and the range of the background field over its spins.
  std::vector<int> cell_medium_;
  std::vector<float> cell_background_lo_Hz_, cell_background_hi_Hz_;
  // The sampler's lattice (one spin per lattice cell at most) with the tissue index of its spin, -1
  // where there is none: whether the scene at p - d holds the same tissue as at p.
  struct Lattice {
    long n[3] = {0, 0, 0};
    double half_m[3] = {0, 0, 0}, step_m[3] = {1, 1, 1};
    std::vector<std::int16_t> medium;
    long index(const Eigen::Vector3d& u) const {
      long c[3];
      for (int a = 0; a < 3; ++a) {
        const double t = std::floor((u[a] + half_m[a]) / step_m[a]);
        if (!(t >= 0.0 && t < static_cast<double>(n[a]))) return -1;
        c[a] = static_cast<long>(t);
      }
      return c[0] + n[0] * (c[1] + n[1] * c[2]);
    }
    int medium_at(const Eigen::Vector3d& u) const {
      const long c = index(u);
      return c < 0 ? -1 : medium[static_cast<std::size_t>(c)];
    }
  };
  Lattice lattice_;
  std::vector<std::uint8_t> clearance_steps_;  // per spin: in-plane lattice steps to another tissue (or none), capped
  std::vector<std::complex<double>> tissue_k_;
  // Translation kernel: the object's k-space contribution and where (read, phase, slice) it was made.
  std::vector<std::complex<double>> kernel_k_;
  Eigen::Vector3d kernel_u_ = Eigen::Vector3d::Zero();
  FrameStats stats_;
  std::vector<std::pair<std::string, double>> setup_wall_s_;
};

}  // namespace mrnav::sim
