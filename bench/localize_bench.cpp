// Capsule localisation end to end on one 256x256x64 volume (one capsule,
// two tissue-like structures, air around a phantom): mrnav's capsule-mri
// pipeline and SVM against the same steps built from ITK 5.2 in the same
// process (STYLE.md, Benchmarks):
//   EM   itk::Statistics::ExpectationMaximizationMixtureModelEstimator on the
//        voxels (3 Gaussian components, mrnav's initial values, as many
//        iterations as mrnav needed to converge); mrnav fits the histogram.
//   mask the same outlier rule on ITK's fitted classes (a plain loop).
//   CC   itk::ConnectedComponentImageFilter, fully connected (26).
//   shape itk::LabelImageToShapeLabelMapFilter (ITK 5.2's form of label shape
//        statistics; perimeter = surface area on) and LabelStatisticsImageFilter
//        for the mean intensity.
//   SVM  mrnav's model on ITK's features (ITK has no SVM).
// Items are voxels; wall time (ITK's filters are multi-threaded).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>
#include <itkConnectedComponentImageFilter.h>
#include <itkExpectationMaximizationMixtureModelEstimator.h>
#include <itkGaussianMixtureModelComponent.h>
#include <itkImage.h>
#include <itkImageToListSampleAdaptor.h>
#include <itkLabelImageToShapeLabelMapFilter.h>
#include <itkLabelStatisticsImageFilter.h>

#include "classify/connected_components.hpp"
#include "classify/gaussian_mixture.hpp"
#include "classify/histogram.hpp"
#include "classify/object_features.hpp"
#include "classify/synthetic_capsule_scene.hpp"
#include "mri/capsule_localizer.hpp"
#include "bench/peer_report.hpp"
#include "mri/phantom_volume.hpp"

namespace {

using FloatImage = itk::Image<float, 3>;
using MaskImage = itk::Image<unsigned char, 3>;
using LabelImage = itk::Image<unsigned int, 3>;
using Sample = itk::Statistics::ImageToListSampleAdaptor<FloatImage>;

constexpr std::array<std::size_t, 3> kDims{256, 256, 64};
constexpr double kVoxels = double(kDims[0] * kDims[1] * kDims[2]);

struct Bench {
  mrnav::classify::SyntheticScene scene;
  mrnav::Volume<float> volume;
  FloatImage::Pointer itk_image;
  std::size_t mrnav_em_iterations = 0;
};

Bench make_bench() {
  Bench b;
  b.scene.geometry = mrnav::mri::centred_geometry(kDims, Eigen::Vector3d(0.8e-3, 0.8e-3, 1.5e-3));
  b.scene.phantom_half_size_m = Eigen::Vector3d(0.08, 0.08, 0.04);
  mrnav::classify::SyntheticCapsule c;
  c.center_m = Eigen::Vector3d(0.012, -0.021, 0.006);
  b.scene.capsules.push_back(c);
  mrnav::classify::SyntheticStructure dark, bright;
  dark.center_m = Eigen::Vector3d(-0.03, 0.02, 0.0);
  bright.center_m = Eigen::Vector3d(0.03, 0.03, -0.01);
  bright.signal_rel = 1.6;
  bright.axis = Eigen::Vector3d(1, 1, 0).normalized();
  b.scene.structures = {dark, bright};
  b.volume = mrnav::classify::render_scene(b.scene, 1);

  const mrnav::VolumeGeometry& g = b.volume.geometry();
  b.itk_image = FloatImage::New();
  FloatImage::RegionType region;
  FloatImage::SpacingType spacing;
  FloatImage::PointType origin;
  FloatImage::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    region.SetSize(a, g.dims[a]);
    spacing[a] = g.spacing_m[a] * 1e3;  // ITK's geometry in mm
    origin[a] = g.origin_m[a] * 1e3;
    for (unsigned r = 0; r < 3; ++r) direction(a, r) = g.direction(a, r);
  }
  b.itk_image->SetRegions(region);
  b.itk_image->SetSpacing(spacing);
  b.itk_image->SetOrigin(origin);
  b.itk_image->SetDirection(direction);
  b.itk_image->Allocate();
  std::copy(b.volume.voxels().begin(), b.volume.voxels().end(), b.itk_image->GetBufferPointer());

  const auto h = mrnav::classify::make_histogram(b.volume.voxels(), 1024, "bench");
  b.mrnav_em_iterations = mrnav::classify::fit_gaussian_mixture(h, {}).iterations;
  return b;
}

struct Found {
  Eigen::Vector3d centroid_mm;
  double volume_mm3;
  double mean;
  bool capsule;
};

// ITK's object steps: fully connected components, label shape (perimeter on)
// and label statistics of the intensities.
struct ItkObjects {
  itk::LabelImageToShapeLabelMapFilter<LabelImage>::Pointer shape;
  itk::LabelStatisticsImageFilter<FloatImage, LabelImage>::Pointer stats;
};

ItkObjects itk_objects(const MaskImage* mask, const FloatImage* image) {
  auto cc = itk::ConnectedComponentImageFilter<MaskImage, LabelImage>::New();
  cc->SetInput(mask);
  cc->FullyConnectedOn();
  ItkObjects out{itk::LabelImageToShapeLabelMapFilter<LabelImage>::New(), itk::LabelStatisticsImageFilter<FloatImage, LabelImage>::New()};
  out.shape->SetInput(cc->GetOutput());
  out.shape->SetComputePerimeter(true);
  out.shape->Update();
  out.stats->SetInput(image);
  out.stats->SetLabelInput(cc->GetOutput());
  out.stats->Update();
  return out;
}

// The ITK-built pipeline; returns every object with the SVM's verdict.
std::vector<Found> itk_localize(const Bench& b, const mrnav::classify::SvmClassifier& model, int* em_iterations = nullptr) {
  // EM on the voxels, started where mrnav starts (uniform means, sigma = range / 6K).
  auto sample = Sample::New();
  sample->SetImage(b.itk_image);
  const auto [lo_it, hi_it] = std::minmax_element(b.volume.voxels().begin(), b.volume.voxels().end());
  const double lo = *lo_it, range = *hi_it - *lo_it;
  using Component = itk::Statistics::GaussianMixtureModelComponent<Sample>;
  using Estimator = itk::Statistics::ExpectationMaximizationMixtureModelEstimator<Sample>;
  auto estimator = Estimator::New();
  estimator->SetSample(sample);
  estimator->SetMaximumIteration(static_cast<int>(b.mrnav_em_iterations));
  Estimator::ProportionVectorType proportions(3);
  std::vector<Component::Pointer> components;
  for (int k = 0; k < 3; ++k) {
    proportions[k] = 1.0 / 3.0;
    Component::ParametersType p(2);
    p[0] = lo + range * (k + 0.5) / 3.0;
    p[1] = std::pow(range / 18.0, 2);  // variance
    components.push_back(Component::New());
    components.back()->SetSample(sample);
    components.back()->SetParameters(p);
    estimator->AddComponent(components.back().GetPointer());
  }
  estimator->SetInitialProportions(proportions);
  estimator->Update();
  if (em_iterations) *em_iterations = estimator->GetCurrentIteration();
  struct Cls {
    double w, mean, sigma;
  };
  std::vector<Cls> cls;
  for (int k = 0; k < 3; ++k) {
    const auto& p = components[k]->GetFullParameters();
    cls.push_back({estimator->GetProportions()[k], p[0], std::sqrt(std::max(p[1], 1e-12))});
  }
  std::sort(cls.begin(), cls.end(), [](const Cls& a, const Cls& c) { return a.mean < c.mean; });
  if (std::getenv("DEBUG_ITK")) for (auto& c : cls) std::printf("itk class w %.4f mean %.1f sigma %.1f\n", c.w, c.mean, c.sigma);
  std::size_t ref = 1;  // heaviest above the lowest, as capsule-mri's "heaviest_signal"
  if (cls[2].w > cls[1].w) ref = 2;
  // Mask: beyond 4 sigma of the reference class (capsule-mri's "outliers").
  auto mask = MaskImage::New();
  mask->CopyInformation(b.itk_image);
  mask->SetRegions(b.itk_image->GetLargestPossibleRegion());
  mask->Allocate();
  const float* v = b.itk_image->GetBufferPointer();
  unsigned char* m = mask->GetBufferPointer();
  double outside_sum = 0.0, outside_n = 0.0;
  for (std::size_t i = 0; i < std::size_t(kVoxels); ++i) {
    m[i] = std::abs(v[i] - cls[ref].mean) > 4.0 * cls[ref].sigma;
    if (!m[i]) {
      outside_sum += v[i];
      outside_n += 1.0;
    }
  }
  const ItkObjects objects = itk_objects(mask, b.itk_image);
  const double reference = outside_sum / outside_n;
  std::vector<Found> out;
  const auto* map = objects.shape->GetOutput();
  const auto& stats = objects.stats;
  for (unsigned n = 0; n < map->GetNumberOfLabelObjects(); ++n) {
    const auto* o = map->GetNthLabelObject(n);
    if (o->GetPhysicalSize() < 4.0) continue;  // capsule-mri's min_volume_mm3
    Found f;
    for (unsigned a = 0; a < 3; ++a) f.centroid_mm[a] = o->GetCentroid()[a];
    f.volume_mm3 = o->GetPhysicalSize();
    f.mean = stats->GetMean(o->GetLabel());
    const std::vector<double> row{std::log10(f.volume_mm3), f.mean / reference};
    f.capsule = model.predict(row).label == mrnav::mri::kCapsuleLabel;
    if (std::getenv("DEBUG_ITK")) std::printf("itk object %.1f mm3 mean %.1f rel %.3f\n", f.volume_mm3, f.mean, row[1]);
    out.push_back(f);
  }
  return out;
}

// The object steps alone, on one mask (mrnav's EM fit and outlier rule):
// mrnav's run labelling + features against ITK's filters.
struct MaskPair {
  mrnav::classify::Mask mask;
  MaskImage::Pointer itk_mask;
  std::size_t min_voxels = 1;
};

MaskPair make_mask(const Bench& b) {
  const auto h = mrnav::classify::make_histogram(b.volume.voxels(), 1024, "bench");
  const auto fit = mrnav::classify::fit_gaussian_mixture(h, {});
  const auto& c = fit.classes;
  const auto& ref = c[2].weight > c[1].weight ? c[2] : c[1];
  MaskPair m{mrnav::classify::Mask(b.volume.geometry(), 0), MaskImage::New(), 1};
  for (std::size_t i = 0; i < b.volume.voxels().size(); ++i) {
    m.mask.voxels()[i] = std::abs(b.volume.voxels()[i] - ref.mean) > 4.0 * ref.sigma;
  }
  m.itk_mask->CopyInformation(b.itk_image);
  m.itk_mask->SetRegions(b.itk_image->GetLargestPossibleRegion());
  m.itk_mask->Allocate();
  std::copy(m.mask.voxels().begin(), m.mask.voxels().end(), m.itk_mask->GetBufferPointer());
  m.min_voxels = static_cast<std::size_t>(std::ceil(4.0 / (b.volume.geometry().spacing_m.prod() * 1e9)));
  return m;
}

void bm_mrnav_objects(benchmark::State& state, const Bench* b, const MaskPair* m) {
  for (auto _ : state) {
    const auto set = mrnav::classify::label_components(m->mask, mrnav::classify::Connectivity::k26, m->min_voxels);
    benchmark::DoNotOptimize(mrnav::classify::compute_object_features(set, b->volume));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

void bm_itk_objects(benchmark::State& state, const Bench* b, const MaskPair* m) {
  for (auto _ : state) {
    const ItkObjects objects = itk_objects(m->itk_mask, b->itk_image);
    benchmark::DoNotOptimize(objects.shape->GetOutput()->GetNumberOfLabelObjects());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

void bm_mrnav(benchmark::State& state, const Bench* b, const mrnav::mri::CapsuleLocalizer* localizer) {
  for (auto _ : state) benchmark::DoNotOptimize(localizer->localize(b->volume));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

void bm_itk(benchmark::State& state, const Bench* b, const mrnav::classify::SvmClassifier* model) {
  for (auto _ : state) benchmark::DoNotOptimize(itk_localize(*b, *model));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  try {
    const Bench b = make_bench();
    const auto localizer = mrnav::mri::CapsuleLocalizer::with_default_model();
    const auto model = mrnav::classify::SvmClassifier::from_json(
        mrnav::json::parse_text(mrnav::mri::default_capsule_model_text(), "built-in model"), "built-in model");

    // Untimed cross-check: both find the one capsule at the same place.
    const Eigen::Vector3d truth_mm = b.scene.capsules[0].center_m * 1e3;
    int itk_iterations = 0;
    const auto theirs = itk_localize(b, model, &itk_iterations);
    const auto ours = localizer.localize(b.volume);
    auto report = [&](const char* who, std::size_t objects, std::size_t capsules, const Eigen::Vector3d& at, double volume) {
      std::printf("%s: %zu objects, %zu capsule(s), capsule at %.2f %.2f %.2f mm (%.2f mm from the centre), %.0f mm3\n", who,
                  objects, capsules, at.x(), at.y(), at.z(), (at - truth_mm).norm(), volume);
    };
    std::size_t our_capsules = 0, their_capsules = 0;
    Eigen::Vector3d our_at = Eigen::Vector3d::Zero(), their_at = our_at;
    double our_volume = 0, their_volume = 0;
    for (const auto& d : ours) {
      if (d.object_class != "capsule") continue;
      ++our_capsules;
      our_at = d.centroid_patient_m * 1e3;
      our_volume = d.volume_m3 * 1e9;
    }
    for (const auto& f : theirs) {
      if (!f.capsule) continue;
      ++their_capsules;
      their_at = f.centroid_mm;
      their_volume = f.volume_mm3;
    }
    std::printf("EM iterations: mrnav (histogram, to convergence) %zu, ITK (voxels, capped at mrnav's) %d\n",
                b.mrnav_em_iterations, itk_iterations);
    report("mrnav", ours.size(), our_capsules, our_at, our_volume);
    report("ITK  ", theirs.size(), their_capsules, their_at, their_volume);
    const bool agree = our_capsules == 1 && their_capsules == 1 && (our_at - their_at).norm() < 0.5;

    const MaskPair masks = make_mask(b);
    for (auto* bm : {benchmark::RegisterBenchmark("mrnav_localize", bm_mrnav, &b, &localizer),
                     benchmark::RegisterBenchmark("itk_em_cc_shape_svm", bm_itk, &b, &model),
                     benchmark::RegisterBenchmark("mrnav_cc26_features", bm_mrnav_objects, &b, &masks),
                     benchmark::RegisterBenchmark("itk_cc_shape_stats", bm_itk_objects, &b, &masks)}) {
      bm->UseRealTime()->Unit(benchmark::kMillisecond);
    }
    mrnav::bench::CollectingReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    const auto ms = [&](const char* name) { return 1e3 * kVoxels / reporter.items_per_s(name); };
    const double ours_ms = ms("mrnav_localize"), theirs_ms = ms("itk_em_cc_shape_svm");
    std::printf("ratio ITK/mrnav time, end to end: %.1f (mrnav %.1f ms, ITK %.1f ms for %zux%zux%zu voxels; target < 30 ms; CPU: %s, %u threads)\n",
                theirs_ms / ours_ms, ours_ms, theirs_ms, kDims[0], kDims[1], kDims[2], mrnav::bench::cpu_model().c_str(),
                std::thread::hardware_concurrency());
    const double ours_obj = ms("mrnav_cc26_features"), theirs_obj = ms("itk_cc_shape_stats");
    std::printf("ratio ITK/mrnav time, objects from one mask (26-CC + shape + mean): %.1f (mrnav %.1f ms, ITK %.1f ms)\n",
                theirs_obj / ours_obj, ours_obj, theirs_obj);
    return agree ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "localize_bench: %s\n", e.what());
    return 1;
  }
}
