#include "register/fused_surface.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

std::string base64(const unsigned char* data, std::size_t n) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const unsigned v = (data[i] << 16) | ((i + 1 < n ? data[i + 1] : 0) << 8) | (i + 2 < n ? data[i + 2] : 0);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < n ? k[(v >> 6) & 63] : '=';
    out += i + 2 < n ? k[v & 63] : '=';
  }
  return out;
}

// The decimated grid: vertex (i, j) at height pixel (j * step_x, i * step_y).
struct Mesh {
  int nx = 0, ny = 0;
  std::vector<Eigen::Vector3f> position;  // x right, y down the image, z up (exaggerated)
  std::vector<Eigen::Vector2f> uv;
  std::vector<unsigned> index;  // triangles
  Eigen::Vector3f min, max;
};

Mesh build_mesh(const FusedSurface& s) {
  if (s.height.empty() || s.height.type() != CV_32F || s.texture.size() != s.height.size())
    throw Error(ErrorCode::kInvalidInput, "fused surface: height and texture must be CV_32F of one size");
  Mesh m;
  m.nx = std::min(s.height.cols, s.max_vertices_per_side);
  m.ny = std::min(s.height.rows, s.max_vertices_per_side);
  cv::Mat h;
  cv::resize(s.height, h, cv::Size(m.nx, m.ny), 0, 0, cv::INTER_AREA);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int r = 0; r < h.rows; ++r)
    for (int c = 0; c < h.cols; ++c)
      if (const float v = h.at<float>(r, c); std::isfinite(v)) {
        lo = std::min(lo, static_cast<double>(v));
        hi = std::max(hi, static_cast<double>(v));
      }
  if (!std::isfinite(lo)) throw Error(ErrorCode::kInvalidInput, "fused surface: the height map has no finite value");
  const double wx = s.pixel_size_x * (s.height.cols - 1), wy = s.pixel_size_y * (s.height.rows - 1);
  const double relief = hi > lo ? s.relief_fraction * std::max(wx, wy) / (hi - lo) : 0.0;
  for (int i = 0; i < m.ny; ++i)
    for (int j = 0; j < m.nx; ++j) {
      float v = h.at<float>(i, j);
      if (!std::isfinite(v)) v = static_cast<float>(lo);
      const double u = m.nx > 1 ? static_cast<double>(j) / (m.nx - 1) : 0.0, w = m.ny > 1 ? static_cast<double>(i) / (m.ny - 1) : 0.0;
      m.position.emplace_back(static_cast<float>(u * wx), static_cast<float>(w * wy), static_cast<float>((v - lo) * relief));
      m.uv.emplace_back(static_cast<float>(u), static_cast<float>(w));
    }
  for (int i = 0; i + 1 < m.ny; ++i)
    for (int j = 0; j + 1 < m.nx; ++j) {
      const unsigned a = static_cast<unsigned>(i * m.nx + j), b = a + 1, c = a + static_cast<unsigned>(m.nx), d = c + 1;
      m.index.insert(m.index.end(), {a, c, b, b, c, d});
    }
  m.min = m.max = m.position.front();
  for (const auto& p : m.position) {
    m.min = m.min.cwiseMin(p);
    m.max = m.max.cwiseMax(p);
  }
  return m;
}

cv::Mat texture_u8(const FusedSurface& s) {
  cv::Mat t = s.texture.clone();
  cv::patchNaNs(t, 0.5);  // uncovered: mid grey
  cv::Mat u8;
  t.convertTo(u8, CV_8U, 255.0);
  return u8;
}

}  // namespace

FusedSurface make_fused_surface(const cv::Mat& height, const cv::Mat& texture, const Eigen::Matrix3d& T, double px, double py) {
  if (height.empty() || height.type() != CV_32F || texture.empty() || texture.type() != CV_32F)
    throw Error(ErrorCode::kInvalidInput, "fused surface: expects CV_32F height and texture");
  FusedSurface s;
  s.height = height.clone();
  s.pixel_size_x = px > 0 ? px : 1.0;
  s.pixel_size_y = py > 0 ? py : 1.0;
  // texture on the height grid: texture(T^-1 p) for each height pixel p.
  const Eigen::Matrix3d Ti = T.inverse();
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = Ti(r, c);
  cv::warpPerspective(texture, s.texture, m, height.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                      std::numeric_limits<float>::quiet_NaN());
  return s;
}

std::string fused_surface_gltf(const FusedSurface& s) {
  const Mesh m = build_mesh(s);
  std::vector<unsigned char> buffer;
  auto append = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    buffer.insert(buffer.end(), b, b + n);
  };
  // glTF is y up: (x, -z_image... ) -> x right, y = height, z = image y (towards the viewer).
  std::vector<float> pos, uv;
  for (const auto& p : m.position) pos.insert(pos.end(), {p.x(), p.z(), p.y()});
  for (const auto& t : m.uv) uv.insert(uv.end(), {t.x(), t.y()});
  append(pos.data(), pos.size() * sizeof(float));
  const std::size_t uv_offset = buffer.size();
  append(uv.data(), uv.size() * sizeof(float));
  const std::size_t index_offset = buffer.size();
  append(m.index.data(), m.index.size() * sizeof(unsigned));
  std::vector<unsigned char> png;
  cv::imencode(".png", texture_u8(s), png);
  const std::size_t n = m.position.size();
  std::ostringstream o;
  o.precision(9);
  o << "{\"asset\":{\"version\":\"2.0\",\"generator\":\"mrnav register --fused-3d\"},"
    << "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
    << "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2,\"material\":0}]}],"
    << "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0},\"metallicFactor\":0,\"roughnessFactor\":1},\"doubleSided\":true}],"
    << "\"textures\":[{\"source\":0,\"sampler\":0}],\"samplers\":[{\"magFilter\":9729,\"minFilter\":9729,\"wrapS\":33071,\"wrapT\":33071}],"
    << "\"images\":[{\"uri\":\"data:image/png;base64," << base64(png.data(), png.size()) << "\"}],"
    << "\"buffers\":[{\"byteLength\":" << buffer.size() << ",\"uri\":\"data:application/octet-stream;base64," << base64(buffer.data(), buffer.size())
    << "\"}],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" << uv_offset << ",\"target\":34962},"
    << "{\"buffer\":0,\"byteOffset\":" << uv_offset << ",\"byteLength\":" << index_offset - uv_offset << ",\"target\":34962},"
    << "{\"buffer\":0,\"byteOffset\":" << index_offset << ",\"byteLength\":" << buffer.size() - index_offset << ",\"target\":34963}],"
    << "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":" << n << ",\"type\":\"VEC3\",\"min\":[" << m.min.x() << ","
    << m.min.z() << "," << m.min.y() << "],\"max\":[" << m.max.x() << "," << m.max.z() << "," << m.max.y() << "]},"
    << "{\"bufferView\":1,\"componentType\":5126,\"count\":" << n << ",\"type\":\"VEC2\"},"
    << "{\"bufferView\":2,\"componentType\":5125,\"count\":" << m.index.size() << ",\"type\":\"SCALAR\"}]}";
  return o.str();
}

cv::Mat render_fused_surface(const FusedSurface& s, const SurfaceView& v) {
  const Mesh m = build_mesh(s);
  const cv::Mat tex = texture_u8(s);
  // View: rotate about z by the azimuth, tilt by the elevation; orthographic.
  const double az = v.azimuth_deg * M_PI / 180, el = v.elevation_deg * M_PI / 180;
  const Eigen::Vector3f centre = 0.5f * (m.min + m.max);
  const Eigen::Matrix3f rz = Eigen::AngleAxisf(static_cast<float>(az), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  // Screen x = rotated x; screen y = rotated y * sin(el) - z * cos(el) (down on the screen); depth along the view.
  const float se = static_cast<float>(std::sin(el)), ce = static_cast<float>(std::cos(el));
  std::vector<Eigen::Vector3f> screen(m.position.size());
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  for (std::size_t k = 0; k < m.position.size(); ++k) {
    const Eigen::Vector3f p = rz * (m.position[k] - centre);
    screen[k] = {p.x(), p.y() * se - p.z() * ce, p.y() * ce + p.z() * se};  // depth: larger is nearer
    lo = lo.cwiseMin(screen[k].head<2>());
    hi = hi.cwiseMax(screen[k].head<2>());
  }
  const float margin = 0.05f;
  const float scale = std::min((1 - 2 * margin) * v.width_px / std::max(hi.x() - lo.x(), 1e-12f),
                               (1 - 2 * margin) * v.height_px / std::max(hi.y() - lo.y(), 1e-12f));
  const Eigen::Vector2f offset(0.5f * v.width_px - scale * 0.5f * (lo.x() + hi.x()), 0.5f * v.height_px - scale * 0.5f * (lo.y() + hi.y()));
  for (auto& p : screen) p.head<2>() = scale * p.head<2>() + offset;
  cv::Mat image(v.height_px, v.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat depth(v.height_px, v.width_px, CV_32F, cv::Scalar(-1e30f));
  const Eigen::Vector3f light = Eigen::Vector3f(-0.4f, -0.5f, 1.0f).normalized();
  for (std::size_t t = 0; t + 2 < m.index.size(); t += 3) {
    const unsigned ia = m.index[t], ib = m.index[t + 1], ic = m.index[t + 2];
    const Eigen::Vector3f& a = screen[ia];
    const Eigen::Vector3f& b = screen[ib];
    const Eigen::Vector3f& c = screen[ic];
    Eigen::Vector3f normal = (m.position[ib] - m.position[ia]).cross(m.position[ic] - m.position[ia]).normalized();
    if (normal.z() < 0) normal = -normal;
    const float shade = 0.35f + 0.65f * std::max(0.0f, normal.dot(light));
    const float area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area) < 1e-9f) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()})))),
              x1 = std::min(v.width_px - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()})))),
              y1 = std::min(v.height_px - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const float px = x + 0.5f, py = y + 0.5f;
        const float w0 = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const float w1 = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const float w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        if (z <= depth.at<float>(y, x)) continue;
        depth.at<float>(y, x) = z;
        const Eigen::Vector2f uv = w0 * m.uv[ia] + w1 * m.uv[ib] + w2 * m.uv[ic];
        const int tx = std::clamp(static_cast<int>(uv.x() * (tex.cols - 1) + 0.5f), 0, tex.cols - 1);
        const int ty = std::clamp(static_cast<int>(uv.y() * (tex.rows - 1) + 0.5f), 0, tex.rows - 1);
        const auto g = static_cast<uchar>(std::clamp(tex.at<uchar>(ty, tx) * shade, 0.0f, 255.0f));
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(g, g, g);
      }
  }
  return image;
}

}  // namespace mrnav::reg
