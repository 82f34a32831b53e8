// A 1024 x 1024 AFM/SEM-like pair registered end to end (read, level, detect,
// describe, match, fit, refine) by mrnav, beside the peers run in this same
// process on the same pair:
//   OpenCV plain SIFT + ratio test + RANSAC (estimateAffinePartial2D, and
//   estimateAffine2D), no refinement;
//   elastix (Debian package, Mattes MI, affine), once from its own centre-of-
//   geometry start and once from mrnav's feature result, when the `elastix`
//   program is on PATH (otherwise the bench says so).
// Prints wall time, time ratio against mrnav and e_rms (eq. 7.9) against the
// known transform for each. Usage: register_bench [repeats=3]

#include <chrono>
#include <cmath>
#include <thread>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "register/pipeline.hpp"
#include "register/scan_reader.hpp"
#include "register/synthetic.hpp"
#include "register/transfer_error.hpp"

namespace fs = std::filesystem;
using namespace mrnav::reg;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Eigen::Matrix3d truth() {
  // Anisotropic scale (the thesis' S.R + t), rotation, shift: ~70 % overlap.
  Eigen::Matrix3d T = sra_matrix({1.06, 0.96, 0.3, 0, 0});
  T.block<2, 1>(0, 2) = Eigen::Vector2d(560, 470) - T.block<2, 2>(0, 0) * Eigen::Vector2d(511.5, 511.5);
  return T;
}

struct Row {
  std::string name;
  double seconds = 0;
  double e_rms = 0;
  std::string note;
};

void write_mhd(const fs::path& path, const cv::Mat& f32) {
  const fs::path raw = fs::path(path).replace_extension(".raw");
  std::ofstream(path) << "ObjectType = Image\nNDims = 2\nDimSize = " << f32.cols << " " << f32.rows
                      << "\nElementType = MET_FLOAT\nElementSpacing = 1 1\nOffset = 0 0\nElementByteOrderMSB = False\n"
                      << "ElementDataFile = " << raw.filename().string() << "\n";
  std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(f32.ptr<float>()), static_cast<std::streamsize>(f32.total() * 4));
}

// Elastix affine: p(x) = A (x - c) + c + t, mapping FIXED (base) points to MOVING (target) points.
struct ElastixAffine {
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  bool ok = false;
};

ElastixAffine read_elastix_affine(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<double> p, c;
  auto numbers = [](const std::string& l) {
    std::vector<double> v;
    std::istringstream s(l.substr(l.find(' ') + 1));
    for (std::string tok; s >> tok;) {
      while (!tok.empty() && tok.back() == ')') tok.pop_back();
      try {
        v.push_back(std::stod(tok));
      } catch (...) {
      }
    }
    return v;
  };
  while (std::getline(in, line)) {
    if (line.rfind("(TransformParameters ", 0) == 0) p = numbers(line);
    if (line.rfind("(CenterOfRotationPoint ", 0) == 0) c = numbers(line);
  }
  ElastixAffine e;
  if (p.size() != 6) return e;
  if (c.size() != 2) c = {0, 0};
  Eigen::Matrix2d a;
  a << p[0], p[1], p[2], p[3];
  const Eigen::Vector2d cc(c[0], c[1]);
  e.M.block<2, 2>(0, 0) = a;
  e.M.block<2, 1>(0, 2) = cc + Eigen::Vector2d(p[4], p[5]) - a * cc;
  e.ok = true;
  return e;
}

void write_elastix_initial(const fs::path& file, const Eigen::Matrix3d& base_to_target) {
  std::ofstream f(file);
  f << "(Transform \"AffineTransform\")\n(NumberOfParameters 6)\n(TransformParameters " << base_to_target(0, 0) << " "
    << base_to_target(0, 1) << " " << base_to_target(1, 0) << " " << base_to_target(1, 1) << " " << base_to_target(0, 2) << " "
    << base_to_target(1, 2) << ")\n(InitialTransformParametersFileName \"NoInitialTransform\")\n(HowToCombineTransforms \"Compose\")\n"
    << "(FixedImageDimension 2)\n(MovingImageDimension 2)\n(FixedInternalImagePixelType \"float\")\n(MovingInternalImagePixelType \"float\")\n"
    << "(Size 1024 1024)\n(Index 0 0)\n(Spacing 1 1)\n(Origin 0 0)\n(Direction 1 0 0 1)\n(UseDirectionCosines \"true\")\n"
    << "(CenterOfRotationPoint 0 0)\n(ResampleInterpolator \"FinalBSplineInterpolator\")\n(FinalBSplineInterpolationOrder 3)\n"
    << "(Resampler \"DefaultResampler\")\n(DefaultPixelValue 0)\n(ResultImageFormat \"mhd\")\n(ResultImagePixelType \"float\")\n";
}

void write_elastix_parameters(const fs::path& file, bool auto_init) {
  std::ofstream f(file);
  f << "(FixedInternalImagePixelType \"float\")\n(MovingInternalImagePixelType \"float\")\n(FixedImageDimension 2)\n"
       "(MovingImageDimension 2)\n(UseDirectionCosines \"true\")\n(Registration \"MultiResolutionRegistration\")\n"
       "(Interpolator \"BSplineInterpolator\")\n(ResampleInterpolator \"FinalBSplineInterpolator\")\n(Resampler \"DefaultResampler\")\n"
       "(FixedImagePyramid \"FixedRecursiveImagePyramid\")\n(MovingImagePyramid \"MovingRecursiveImagePyramid\")\n"
       "(Optimizer \"AdaptiveStochasticGradientDescent\")\n(Transform \"AffineTransform\")\n(Metric \"AdvancedMattesMutualInformation\")\n"
       "(AutomaticScalesEstimation \"true\")\n(AutomaticTransformInitialization \""
    << (auto_init ? "true" : "false")
    << "\")\n(HowToCombineTransforms \"Compose\")\n(NumberOfHistogramBins 32)\n(NumberOfResolutions 3)\n"
       "(MaximumNumberOfIterations 300)\n(NumberOfSpatialSamples 4096)\n(NewSamplesEveryIteration \"true\")\n"
       "(ImageSampler \"RandomCoordinate\")\n(BSplineInterpolationOrder 1)\n(FinalBSplineInterpolationOrder 3)\n"
       "(DefaultPixelValue 0)\n(WriteResultImage \"false\")\n(ResultImageFormat \"mhd\")\n";
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const fs::path dir = fs::temp_directory_path() / ("mrnav_register_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);

  // The pair: a 1024 x 1024 scene (SEM-like base, 16-bit PNG) and a 1024 x 1024
  // target through the AFM effects (dilation, ramp, noise; 16-bit TIFF height map).
  SceneOptions scene_o;
  scene_o.width_px = scene_o.height_px = 1024;
  scene_o.objects_per_side = 24;
  const SyntheticPair pair = make_synthetic_pair(render_scene(scene_o), truth(), 1024, 1024,
                                                 {.dilation_x_px = 1, .dilation_y_px = 1, .ramp_intensity = 0.4, .noise_sigma = 0.04});
  cv::Mat b16, t16;
  pair.base.convertTo(b16, CV_16U, 65535);
  pair.target.convertTo(t16, CV_16U, 65535);
  cv::imwrite((dir / "base.png").string(), b16);
  cv::imwrite((dir / "target.tif").string(), t16);
  const ImageSize bs{1024, 1024}, ts{1024, 1024};

  std::vector<Row> rows;
  // mrnav, end to end from the files.
  RegistrationResult last;
  auto run_mrnav = [&] {
    const auto t0 = Clock::now();
    const Scan base = read_scan(dir / "base.png", {});
    const Scan target = read_scan(dir / "target.tif", {});
    RegistrationOptions o;  // the defaults of `mrnav register`: sift, sift, sra, msac, nmi
    last = register_scans(base, target, o);
    return since(t0);
  };
  // OpenCV plain SIFT + ratio test + RANSAC on the same files.
  struct CvResult {
    Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
    int inliers = 0;
  };
  auto run_opencv = [&](bool partial, CvResult& out) {
    const auto t0 = Clock::now();
    const cv::Mat b = cv::imread((dir / "base.png").string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat t = cv::imread((dir / "target.tif").string(), cv::IMREAD_GRAYSCALE);
    auto sift = cv::SIFT::create();
    std::vector<cv::KeyPoint> kb, kt;
    cv::Mat db, dt;
    sift->detectAndCompute(b, cv::noArray(), kb, db);
    sift->detectAndCompute(t, cv::noArray(), kt, dt);
    std::vector<std::vector<cv::DMatch>> m;
    cv::BFMatcher(cv::NORM_L2).knnMatch(dt, db, m, 2);
    std::vector<cv::Point2f> pt, pb;
    for (const auto& x : m)
      if (x.size() == 2 && x[0].distance < 0.8f * x[1].distance) {
        pt.push_back(kt[static_cast<std::size_t>(x[0].queryIdx)].pt);
        pb.push_back(kb[static_cast<std::size_t>(x[0].trainIdx)].pt);
      }
    std::vector<uchar> mask;
    const cv::Mat a = partial ? cv::estimateAffinePartial2D(pt, pb, mask, cv::RANSAC, 3.0) : cv::estimateAffine2D(pt, pb, mask, cv::RANSAC, 3.0);
    const double s = since(t0);
    out = {};
    if (!a.empty()) {
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) out.T(r, c) = a.at<double>(r, c);
      out.inliers = cv::countNonZero(mask);
    }
    return s;
  };
  // Interleaved, so that all three see the same load on a shared machine.
  double best = 1e9, best_partial = 1e9, best_affine = 1e9;
  CvResult partial_r, affine_r;
  for (int i = 0; i < repeats; ++i) {
    best = std::min(best, run_mrnav());
    best_partial = std::min(best_partial, run_opencv(true, partial_r));
    best_affine = std::min(best_affine, run_opencv(false, affine_r));
  }
  if (!last.found) {
    std::cerr << "mrnav found no registration: " << last.failure << "\n";
    return 1;
  }
  rows.push_back({"mrnav (sift, sra, msac, nmi refine)", best, rms_transfer_error(last.T_base_target, truth(), bs, ts),
                  std::to_string(last.distinct_inliers) + " inliers; feature step e_rms " +
                      std::to_string(rms_transfer_error(last.T_feature, truth(), bs, ts)) + " px"});
  {
    std::ostringstream s;
    const auto& t = last.timings;
    s << "stages (last run): preprocess " << t.preprocess_s << " s, detect+describe " << t.detect_s + t.describe_s << ", match "
      << t.match_s << ", fit " << t.fit_s << ", refine " << t.refine_s << " (" << last.refinement.evaluations << " evaluations)";
    rows.back().note += "\n    " + s.str();
  }
  rows.push_back({"OpenCV SIFT + RANSAC, estimateAffinePartial2D (similarity)", best_partial,
                  rms_transfer_error(partial_r.T, truth(), bs, ts), std::to_string(partial_r.inliers) + " inliers"});
  rows.push_back({"OpenCV SIFT + RANSAC, estimateAffine2D (affine)", best_affine, rms_transfer_error(affine_r.T, truth(), bs, ts),
                  std::to_string(affine_r.inliers) + " inliers"});

  // elastix, when installed.
  if (std::system("command -v elastix > /dev/null 2>&1") == 0) {
    write_mhd(dir / "fixed.mhd", pair.base);
    write_mhd(dir / "moving.mhd", pair.target);
    for (int from_features = 0; from_features <= 1; ++from_features) {
      const fs::path out = dir / (from_features ? "elastix_init" : "elastix_auto");
      fs::create_directories(out);
      write_elastix_parameters(dir / "affine.txt", !from_features);
      std::string cmd = "elastix -f '" + (dir / "fixed.mhd").string() + "' -m '" + (dir / "moving.mhd").string() + "' -p '" +
                        (dir / "affine.txt").string() + "' -out '" + out.string() + "'";
      if (from_features) {
        write_elastix_initial(dir / "init.txt", last.T_feature.inverse());  // elastix maps fixed (base) -> moving (target)
        cmd += " -t0 '" + (dir / "init.txt").string() + "'";
      }
      cmd += " > '" + (out / "stdout.txt").string() + "' 2>&1";
      const auto t0 = Clock::now();
      const int rc = std::system(cmd.c_str());
      const double s = since(t0);
      const ElastixAffine e = read_elastix_affine(out / "TransformParameters.0.txt");
      if (rc != 0 || !e.ok) {
        rows.push_back({from_features ? "elastix (from mrnav features)" : "elastix (auto init)", s, -1, "elastix failed, see " + out.string()});
        continue;
      }
      // Total fixed -> moving: elastix composes T(x) = T_found(T_initial(x)).
      Eigen::Matrix3d base_to_target = e.M;
      if (from_features) base_to_target = e.M * last.T_feature.inverse();
      rows.push_back({from_features ? "elastix Mattes MI affine (from mrnav's feature result)" : "elastix Mattes MI affine (own start)", s,
                      rms_transfer_error(base_to_target.inverse(), truth(), bs, ts), "one run (process start included)"});
    }
  } else {
    rows.push_back({"elastix", 0, -1, "not installed (Debian package `elastix`): not compared"});
  }

  double load[1] = {0};
  getloadavg(load, 1);
  std::cout << "register_bench: 1024 x 1024 synthetic pair (thesis 7.2.3: dilation 1 px, ramp 0.4, noise 0.04; S.R+t truth), best of "
            << repeats << " runs, one process; " << std::thread::hardware_concurrency() << " hardware threads, load average "
            << load[0] << " at the end\n";
  const double ref = rows.front().seconds;
  for (const auto& r : rows) {
    std::cout << "  " << r.name << ": " << r.seconds << " s";
    if (r.seconds > 0) std::cout << " (x" << r.seconds / ref << " of mrnav)";
    if (!std::isfinite(r.e_rms)) std::cout << ", e_rms undefined (a singular or non-overlapping transform: a wrong result)";
    else if (r.e_rms >= 0) std::cout << ", e_rms " << r.e_rms << " px";
    std::cout << "; " << r.note << "\n";
  }
  fs::remove_all(dir);
  return 0;
}
