// mrnav's OpenIGTLink codec against Debian's libopenigtlink 1.11 (the reference
// implementation): messages packed by the library decode with mrnav's codec
// (header, CRC, IMAGE geometry with its centre convention, TRANSFORM, POINT,
// STRING), and mrnav's IMAGE and STRING unpack in the library with a valid CRC.

#include <gtest/gtest.h>

#include <igtlImageMessage.h>
#include <igtlMessageHeader.h>
#include <igtlPointMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>

#include <cstring>

#include "control/igtl_message.hpp"
#include "control/igtl_types.hpp"

namespace mrnav::control::igtl {
namespace {

template <typename M>
std::vector<std::uint8_t> packed(M& msg) {
  msg->Pack();
  const auto* p = static_cast<const std::uint8_t*>(msg->GetPackPointer());
  return std::vector<std::uint8_t>(p, p + msg->GetPackSize());
}

TEST(IgtlLibrary, LibraryImageDecodesWithItsGeometry) {
  auto img = ::igtl::ImageMessage::New();
  img->SetDeviceName("Imager");
  img->SetDimensions(4, 3, 2);
  img->SetSpacing(1.0f, 2.0f, 5.0f);
  img->SetScalarType(::igtl::ImageMessage::TYPE_UINT16);
  // The library does not swap scalars: they go as written (host order) and the header says what the
  // caller set (its default claims big-endian). Written here in host order, so say so.
  const std::uint16_t probe = 1;
  img->SetEndian(*reinterpret_cast<const std::uint8_t*>(&probe) == 1 ? ::igtl::ImageMessage::ENDIAN_LITTLE
                                                                     : ::igtl::ImageMessage::ENDIAN_BIG);
  img->SetOrigin(10.0f, 20.0f, 30.0f);  // RAS mm: the centre of the volume in OpenIGTLink
  float t[3] = {1, 0, 0}, s[3] = {0, 1, 0}, n[3] = {0, 0, 1};
  img->SetNormals(t, s, n);
  img->AllocateScalars();
  auto* px = static_cast<std::uint16_t*>(img->GetScalarPointer());
  for (int i = 0; i < 24; ++i) px[i] = static_cast<std::uint16_t>(100 + i);
  const Message m = decode_message(packed(img));
  EXPECT_EQ(m.header.type, "IMAGE");
  EXPECT_EQ(m.header.device, "Imager");
  const Volume<float> v = decode_image(m);
  EXPECT_EQ(v.dims(), (std::array<std::size_t, 3>{4, 3, 2}));
  for (int i = 0; i < 24; ++i) EXPECT_FLOAT_EQ(v.voxels()[static_cast<std::size_t>(i)], 100.0f + i);
  EXPECT_TRUE(v.geometry().spacing_m.isApprox(Eigen::Vector3d(1e-3, 2e-3, 5e-3), 1e-9));
  // The centre, in LPS, is the geometric centre of the voxel centres.
  const Eigen::Vector3d center = v.geometry().index_to_patient(Eigen::Vector3d(1.5, 1.0, 0.5));
  EXPECT_TRUE(center.isApprox(Eigen::Vector3d(-0.010, -0.020, 0.030), 1e-9)) << center.transpose();
}

TEST(IgtlLibrary, MrnavImageUnpacksInTheLibrary) {
  VolumeGeometry g;
  g.dims = {5, 4, 1};
  g.spacing_m = {2e-3, 2e-3, 10e-3};
  g.origin_m = {0.01, -0.02, 0.0};
  Volume<float> v(g);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) v.voxels()[i] = static_cast<float>(i);
  const std::vector<std::uint8_t> bytes = encode_message("IMAGE", "Frame", encode_image(v), 0.0, 1);
  auto header = ::igtl::MessageHeader::New();
  header->InitPack();
  std::memcpy(header->GetPackPointer(), bytes.data(), kHeaderSize);
  header->Unpack();
  auto img = ::igtl::ImageMessage::New();
  img->SetMessageHeader(header);
  img->AllocatePack();
  ASSERT_EQ(static_cast<std::size_t>(img->GetPackBodySize()), bytes.size() - kHeaderSize);
  std::memcpy(img->GetPackBodyPointer(), bytes.data() + kHeaderSize, bytes.size() - kHeaderSize);
  const int flags = img->Unpack(1);  // 1: check the CRC
  EXPECT_TRUE(flags & ::igtl::MessageHeader::UNPACK_BODY) << "the library rejected mrnav's body or CRC";
  int dims[3];
  img->GetDimensions(dims);
  EXPECT_EQ(dims[0], 5);
  EXPECT_EQ(dims[1], 4);
  float origin[3];
  img->GetOrigin(origin);
  // RAS centre: LPS (10 + 4 mm, -20 + 3 mm, 0) negated in x and y.
  EXPECT_NEAR(origin[0], -14.0f, 1e-4);
  EXPECT_NEAR(origin[1], 17.0f, 1e-4);
  EXPECT_EQ(img->GetScalarType(), ::igtl::ImageMessage::TYPE_FLOAT32);
}

TEST(IgtlLibrary, LibraryTransformPointAndStringDecode) {
  auto tr = ::igtl::TransformMessage::New();
  tr->SetDeviceName("PLANE_0");
  ::igtl::Matrix4x4 mat;
  ::igtl::IdentityMatrix(mat);
  mat[0][3] = 1.0f, mat[1][3] = 2.0f, mat[2][3] = 3.0f;
  mat[0][0] = 0.0f, mat[0][1] = -1.0f, mat[1][0] = 1.0f, mat[1][1] = 0.0f;  // 90 deg about z
  tr->SetMatrix(mat);
  const Pose p = decode_transform(decode_message(packed(tr)));
  EXPECT_TRUE(p.translation_m.isApprox(Eigen::Vector3d(-1e-3, -2e-3, 3e-3), 1e-7));
  Eigen::Matrix3d ras;
  ras << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_TRUE(p.rotation.isApprox(flip_ras_lps(ras), 1e-7));

  auto pt = ::igtl::PointMessage::New();
  pt->SetDeviceName("Capsule");
  auto e = ::igtl::PointElement::New();
  e->SetName("capsule 0");
  e->SetGroupName("Capsule");
  e->SetPosition(10.0f, -20.0f, 5.0f);
  e->SetRadius(3.0f);
  pt->AddPointElement(e);
  const auto points = decode_points(decode_message(packed(pt)));
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].name, "capsule 0");
  EXPECT_TRUE(points[0].position_m.isApprox(Eigen::Vector3d(-0.010, 0.020, 0.005), 1e-7));

  auto st = ::igtl::StringMessage::New();
  st->SetDeviceName("PROPULSION");
  st->SetString(R"({"duration_ms": 5})");
  EXPECT_EQ(decode_string(decode_message(packed(st))), R"({"duration_ms": 5})");
}

}  // namespace
}  // namespace mrnav::control::igtl
