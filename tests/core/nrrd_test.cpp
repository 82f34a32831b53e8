#include "core/nrrd.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {

TEST(Nrrd, RoundTripKeepsGeometryAndVoxels) {
  VolumeGeometry g;
  g.dims = {5, 4, 3};
  g.spacing_m = {0.7e-3, 0.8e-3, 2.5e-3};
  g.origin_m = {-12.5e-3, 3.25e-3, 40e-3};
  g.direction = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Volume<float> v(g);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) v.voxels()[i] = 0.5f * float(i) - 3.0f;
  const auto path = testing::scratch_dir() / "v.nrrd";
  write_nrrd(v, path);
  const Volume<float> back = read_nrrd(path);
  EXPECT_TRUE(back.geometry().approx_equal(g, 1e-12, 1e-12));
  EXPECT_EQ(back.voxels(), v.voxels());
}

TEST(Nrrd, HeaderIsWhatSlicerReads) {
  VolumeGeometry g;
  g.dims = {2, 2, 2};
  g.spacing_m = {1e-3, 2e-3, 3e-3};
  const auto path = testing::scratch_dir() / "h.nrrd";
  write_nrrd(Volume<float>(g), path);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("space: left-posterior-superior\n"), std::string::npos);
  EXPECT_NE(text.find("space directions: (1,0,0) (0,2,0) (0,0,3)\n"), std::string::npos);
  EXPECT_NE(text.find("sizes: 2 2 2\n"), std::string::npos);
}

TEST(Nrrd, BadFilesAreRefusedWithTheirName) {
  const auto dir = testing::scratch_dir();
  {
    std::ofstream(dir / "junk.nrrd") << "hello\n";
    std::ofstream(dir / "short.nrrd") << "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\n"
                                         "space directions: (1,0,0) (0,1,0) (0,0,1)\nencoding: raw\n\nabc";
  }
  for (const char* name : {"junk.nrrd", "short.nrrd"}) {
    try {
      read_nrrd(dir / name);
      FAIL() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mrnav
