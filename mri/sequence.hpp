#pragma once
// The sequence model: a list of blocks, each holding at most one RF pulse,
// one gradient per axis, one ADC and labels, as in Pulseq (the file format
// real scanners and simulators share; specification at pulseq.github.io).
// Readers, writers, builders and the Bloch engine all speak this model.
//
// Units follow Pulseq so files round-trip without rounding: RF amplitude in
// Hz (gamma_bar * B1), gradients in Hz/m (gamma_bar * G), times in seconds,
// phases in radians. Every event time is relative to the start of its block.
// Gradients are along the scanner's physical x, y, z (B0 along +z).

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mri/shared_samples.hpp"

namespace mrnav::mri {

// RF pulse. The complex B1(t) = amplitude_Hz * magnitude[i] * exp(i (phase[i] + phase_offset_rad)),
// sample i held constant over [delay_s + t_s[i] - dt/2, delay_s + t_s[i] + dt/2) on the RF raster.
// Shapes are stored decompressed; magnitude is normalised to peak 1 by the writer's convention,
// phase in radians (Pulseq stores it in units of 2 pi).
struct RfPulse {
  double amplitude_Hz = 0.0;
  // Shared by the copies of a pulse (mri/shared_samples.hpp): a sequence's blocks hold one array.
  SharedSamples magnitude;  // [1]
  SharedSamples phase_rad;  // same length as magnitude
  SharedSamples t_s;        // sample centres from the pulse start (uniform: (i + 0.5) * raster)
  double raster_s = 1e-6;         // dwell of one sample
  double shape_duration_s = 0.0;  // from the pulse start (after delay) to its end
  double delay_s = 0.0;
  double freq_offset_Hz = 0.0;
  double phase_offset_rad = 0.0;
  double center_s = -1.0;  // v1.5: time of the effective rotation centre from the pulse start; < 0: unknown
  char use = 'u';          // v1.5: e(xcitation), r(efocusing), i(nversion), s(aturation), p(reparation), u(ndefined)
  // t_s came from an explicit time shape: B1 is then piecewise linear between the samples (Pulseq
  // time-shaped RF), shape_duration_s = t_s.back(); otherwise each sample is held over raster_s.
  bool time_shaped = false;
  // v1.5: offsets proportional to the scanner field (total = freq_offset_Hz + freq_ppm * 1e-6 * gamma_bar * B0);
  // kept as read, the engine applies them when it knows B0.
  double freq_ppm = 0.0;
  double phase_ppm = 0.0;  // [rad/MHz of the Larmor frequency]

  double duration_s() const;  // delay + shape duration
};

// A gradient on one axis: a trapezoid or an arbitrary waveform.
struct Gradient {
  enum class Kind { kTrapezoid, kArbitrary };
  Kind kind = Kind::kTrapezoid;
  double amplitude_Hz_per_m = 0.0;
  double delay_s = 0.0;
  // Trapezoid timing.
  double rise_s = 0.0, flat_s = 0.0, fall_s = 0.0;
  // Arbitrary: value amplitude * waveform[i] at time t_s[i] from the gradient start (after delay),
  // piecewise linear in between; first/last are the values at the waveform's ends (v1.5 stores them,
  // older versions imply 0 for uniformly shaped gradients that start/end at block edges).
  std::vector<double> waveform;  // [1]
  std::vector<double> t_s;
  double first = 0.0, last = 0.0;  // [1], scaled by amplitude
  double raster_s = 1e-5;          // uniform sample spacing (for writing)
  double shape_duration_s = 0.0;   // from the gradient start (after delay) to its end
  bool time_shaped = false;        // t_s came from an explicit time shape (else (i + 0.5) * raster)

  double duration_s() const;  // delay + waveform duration
  double area_Hz_s_per_m() const;  // integral of the gradient over time [1/m]
  // Breakpoints (time from block start, value in Hz/m) of the piecewise-linear waveform,
  // including zeros at its ends for trapezoids.
  struct Point {
    double t_s;
    double value_Hz_per_m;
  };
  std::vector<Point> breakpoints() const;
};

struct Adc {
  std::size_t num_samples = 0;
  double dwell_s = 0.0;
  double delay_s = 0.0;
  double freq_offset_Hz = 0.0;
  double phase_offset_rad = 0.0;
  double freq_ppm = 0.0, phase_ppm = 0.0;  // v1.5, as for RfPulse

  // Sample i is taken at delay + (i + 0.5) * dwell from the block start (Pulseq convention).
  double sample_time_s(std::size_t i) const { return delay_s + (static_cast<double>(i) + 0.5) * dwell_s; }
  double duration_s() const { return delay_s + static_cast<double>(num_samples) * dwell_s; }
};

// Pulseq LABELSET / LABELINC extension entry (LIN, PAR, SLC, ECO, REP, SET, SEG, AVG, NAV, REV, ...).
struct Label {
  enum class Op { kSet, kInc };
  Op op = Op::kSet;
  std::string name;
  int value = 0;
};

struct Block {
  double duration_s = 0.0;
  std::optional<RfPulse> rf;
  std::optional<Gradient> gx, gy, gz;
  std::optional<Adc> adc;
  std::vector<Label> labels;

  const std::optional<Gradient>& gradient(int axis) const { return axis == 0 ? gx : axis == 1 ? gy : gz; }
  std::optional<Gradient>& gradient(int axis) { return axis == 0 ? gx : axis == 1 ? gy : gz; }
};

struct RasterTimes {
  double gradient_s = 1e-5;
  double rf_s = 1e-6;
  double adc_s = 1e-7;
  double block_s = 1e-5;
};

struct Sequence {
  int version_major = 1, version_minor = 4, version_revision = 0;
  RasterTimes raster;
  std::map<std::string, std::string> definitions;  // all [DEFINITIONS] as read (FOV, Name, ...)
  std::vector<Block> blocks;

  double duration_s() const;
  std::size_t adc_count() const;      // ADC events
  std::size_t sample_count() const;   // ADC samples in all
  // Start time of every block (size blocks + 1; the last entry is the total duration).
  std::vector<double> block_starts_s() const;
};

}  // namespace mrnav::mri
