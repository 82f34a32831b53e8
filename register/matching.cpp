#include "register/matching.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

cv::Mat as_mat(const DescriptorMatrix& m) {
  return cv::Mat(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_32F, const_cast<float*>(m.data()));
}

std::vector<std::vector<cv::DMatch>> knn(const cv::Mat& query, const cv::Mat& train, int k, MatchMethod method) {
  std::vector<std::vector<cv::DMatch>> out;
  if (method == MatchMethod::kFlann) {
    cv::FlannBasedMatcher matcher(cv::makePtr<cv::flann::KDTreeIndexParams>(4), cv::makePtr<cv::flann::SearchParams>(64));
    matcher.knnMatch(query, train, out, k);
  } else {
    cv::BFMatcher(cv::NORM_L2).knnMatch(query, train, out, k);
  }
  return out;
}

}  // namespace

std::vector<Match> match_descriptors(const DescriptorMatrix& base, const DescriptorMatrix& target, const MatchOptions& o) {
  if (base.rows() == 0 || target.rows() == 0) return {};
  if (base.cols() != target.cols())
    throw Error(ErrorCode::kInvalidInput, "match_descriptors: descriptor lengths differ (" + std::to_string(base.cols()) + " vs " +
                                              std::to_string(target.cols()) + ")");
  const cv::Mat b = as_mat(base), t = as_mat(target);
  const auto forward = knn(t, b, base.rows() >= 2 ? 2 : 1, o.method);
  std::vector<int> best_target_of_base;
  if (o.mutual) {
    best_target_of_base.assign(static_cast<std::size_t>(base.rows()), -1);
    for (const auto& m : knn(b, t, 1, o.method))
      if (!m.empty()) best_target_of_base[static_cast<std::size_t>(m[0].queryIdx)] = m[0].trainIdx;
  }
  std::vector<Match> out;
  for (const auto& m : forward) {
    if (m.empty()) continue;
    Match x;
    x.target = m[0].queryIdx;
    x.base = m[0].trainIdx;
    x.distance = m[0].distance;
    x.ratio = m.size() > 1 && m[1].distance > 0 ? m[0].distance / m[1].distance : 0.0f;
    if (o.ratio < 1.0 && m.size() > 1 && !(x.ratio < o.ratio)) continue;
    if (o.mutual && best_target_of_base[static_cast<std::size_t>(x.base)] != x.target) continue;
    out.push_back(x);
  }
  return out;
}

}  // namespace mrnav::reg
