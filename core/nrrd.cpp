#include "core/nrrd.hpp"

#include <zlib.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "core/staged_output.hpp"
#include "core/units.hpp"

namespace mrnav {
namespace {

std::string vector_mm(const Eigen::Vector3d& v_m) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << units::m_to_mm(v_m[0]) << "," << units::m_to_mm(v_m[1]) << "," << units::m_to_mm(v_m[2]) << ")";
  return s.str();
}

[[noreturn]] void bad(const std::filesystem::path& path, const std::string& what) {
  throw Error(ErrorCode::kInvalidInput, path.string() + ": " + what);
}

Eigen::Vector3d parse_vector_mm(const std::filesystem::path& path, const std::string& text) {
  Eigen::Vector3d v;
  char c1 = 0, c2 = 0, c3 = 0, c4 = 0;
  std::istringstream s(text);
  if (!(s >> c1 >> v[0] >> c2 >> v[1] >> c3 >> v[2] >> c4) || c1 != '(' || c2 != ',' || c3 != ',' || c4 != ')') {
    bad(path, "bad NRRD vector \"" + text + "\", expected (x,y,z)");
  }
  return v * 1e-3;
}

template <typename T>
void convert_voxels(const std::vector<char>& raw, bool big_endian, std::vector<float>& out) {
  const std::size_t n = out.size();
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, raw.data() + i * sizeof(T), sizeof(T));
    if (big_endian != (std::endian::native == std::endian::big)) {
      for (std::size_t b = 0; b < sizeof(T) / 2; ++b) std::swap(bytes[b], bytes[sizeof(T) - 1 - b]);
    }
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    out[i] = static_cast<float>(value);
  }
}

std::vector<char> inflate_gzip(const std::filesystem::path& path, const std::vector<char>& packed, std::size_t expected) {
  std::vector<char> out(expected);
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) bad(path, "zlib init failed");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
  z.avail_in = static_cast<uInt>(packed.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = inflate(&z, Z_FINISH);
  inflateEnd(&z);
  if (rc != Z_STREAM_END || z.total_out != expected) bad(path, "gzip voxel data truncated or corrupt");
  return out;
}

}  // namespace

void write_nrrd(const Volume<float>& volume, const std::filesystem::path& path) {
  static_assert(std::endian::native == std::endian::little, "NRRD writer assumes a little-endian host");
  const auto& g = volume.geometry();
  StagedPath staged(path, StagedPath::Kind::kFile);
  {
    std::ofstream out(staged.staging(), std::ios::binary);
    if (!out) throw Error(ErrorCode::kInvalidInput, staged.staging().string() + ": cannot write");
    out << "NRRD0004\n"
        << "# written by mrnav; geometry in DICOM patient coordinates (LPS), mm\n"
        << "type: float\ndimension: 3\nspace: left-posterior-superior\n"
        << "sizes: " << g.dims[0] << " " << g.dims[1] << " " << g.dims[2] << "\n"
        << "space directions: " << vector_mm(g.direction.col(0) * g.spacing_m[0]) << " "
        << vector_mm(g.direction.col(1) * g.spacing_m[1]) << " " << vector_mm(g.direction.col(2) * g.spacing_m[2])
        << "\n"
        << "kinds: domain domain domain\nendian: little\nencoding: raw\n"
        << "space origin: " << vector_mm(g.origin_m) << "\n\n";
    out.write(reinterpret_cast<const char*>(volume.voxels().data()),
              static_cast<std::streamsize>(volume.voxels().size() * sizeof(float)));
    out.close();  // a failure to flush the last block must not be renamed into place
    if (!out) throw Error(ErrorCode::kInvalidInput, staged.staging().string() + ": write failed");
  }
  staged.commit();
}

Volume<float> read_nrrd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || line.rfind("NRRD000", 0) != 0) bad(path, "not a NRRD file (no NRRD000x magic)");
  std::map<std::string, std::string> fields;
  while (std::getline(in, line) && !line.empty()) {
    if (line[0] == '#') continue;
    const auto colon = line.find(": ");
    if (colon == std::string::npos) continue;  // key:=value pairs are metadata we do not need
    fields[line.substr(0, colon)] = line.substr(colon + 2);
  }
  auto field = [&](const std::string& key) -> const std::string& {
    auto it = fields.find(key);
    if (it == fields.end()) bad(path, "missing NRRD field \"" + key + "\"");
    return it->second;
  };
  if (field("dimension") != "3") bad(path, "dimension " + field("dimension") + " unsupported, expected 3");
  VolumeGeometry g;
  {
    std::istringstream s(field("sizes"));
    if (!(s >> g.dims[0] >> g.dims[1] >> g.dims[2])) bad(path, "bad sizes \"" + field("sizes") + "\"");
  }
  if (fields.count("space") && fields["space"] != "left-posterior-superior" && fields["space"] != "LPS") {
    bad(path, "space \"" + fields["space"] + "\" unsupported, expected left-posterior-superior");
  }
  {
    std::istringstream s(field("space directions"));
    for (int a = 0; a < 3; ++a) {
      std::string token;
      s >> token;
      const Eigen::Vector3d axis = parse_vector_mm(path, token);
      g.spacing_m[a] = axis.norm();
      if (g.spacing_m[a] <= 0) bad(path, "zero space direction");
      g.direction.col(a) = axis / g.spacing_m[a];
    }
  }
  g.origin_m = fields.count("space origin") ? parse_vector_mm(path, fields["space origin"]) : Eigen::Vector3d::Zero();

  const std::string& type = field("type");
  const std::size_t bytes = (type == "float") ? 4 : (type == "short" || type == "ushort" || type == "int16" || type == "uint16") ? 2
                            : (type == "uchar" || type == "uint8") ? 1 : 0;
  if (bytes == 0) bad(path, "voxel type \"" + type + "\" unsupported");
  const bool big_endian = fields.count("endian") && fields["endian"] == "big";
  const std::string& encoding = field("encoding");
  const std::vector<char> rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t expected = g.voxel_count() * bytes;
  std::vector<char> raw;
  if (encoding == "raw") {
    if (rest.size() < expected) bad(path, "voxel data truncated: " + std::to_string(rest.size()) + " of " + std::to_string(expected) + " bytes");
    raw.assign(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(expected));
  } else if (encoding == "gzip" || encoding == "gz") {
    raw = inflate_gzip(path, rest, expected);
  } else {
    bad(path, "encoding \"" + encoding + "\" unsupported, expected raw or gzip");
  }
  Volume<float> volume(g);
  if (type == "float") convert_voxels<float>(raw, big_endian, volume.voxels());
  else if (type == "short" || type == "int16") convert_voxels<std::int16_t>(raw, big_endian, volume.voxels());
  else if (bytes == 2) convert_voxels<std::uint16_t>(raw, big_endian, volume.voxels());
  else convert_voxels<std::uint8_t>(raw, big_endian, volume.voxels());
  return volume;
}

}  // namespace mrnav
