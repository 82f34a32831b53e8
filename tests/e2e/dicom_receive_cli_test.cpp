// mrnav dicom-receive (issue 7) against real storage SCUs on loopback: DCMTK's
// storescu sends the real MR files of ../shared/data/dicom; every instance arrives,
// lands in OUT/<study>/<series>/<sop>.dcm with the same dataset and transfer syntax,
// series are grouped as sent (the tri-plane scouts' three series, the radial
// series, the multi-echo series), nothing half-written is left; a simulated
// capsule series is localised on arrival (--localize); datasets without SOP or
// series UIDs are refused with a status that names the reason (DCMTK's DcmSCU as
// the peer, since storescu itself will not send a file without SOP UIDs); bad
// options exit 2 naming them.

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "classify/synthetic_capsule_scene.hpp"
#include "mri/dicom_writer.hpp"
#include "tests/testing/idle_connections.hpp"
#include "tests/testing/test_paths.hpp"

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <dcmtk/dcmnet/scu.h>

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::mrnav_cmd;
using testing::quoted;
using testing::run_command;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool have_storescu() { return run_command("command -v storescu").exit_code == 0; }

// The receiver in the background; stop() sends SIGTERM and waits for its summary line.
class Receiver {
 public:
  Receiver(const fs::path& dir, const std::string& args) : dir_(dir) {
    const auto r = run_command(mrnav_cmd("dicom-receive --port 0 --port-file " + quoted(dir / "port") + " --out " + quoted(dir / "out") +
                                         " " + args) +
                               " > " + quoted(dir / "receiver.log") + " 2> " + quoted(dir / "receiver.err") + " & echo $! > " +
                               quoted(dir / "pid"));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    for (int i = 0; i < 300 && !fs::exists(dir / "port"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream(dir / "port") >> port_;
    std::ifstream(dir / "pid") >> pid_;
  }
  ~Receiver() { stop(); }
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    pid_ = 0;
    for (int i = 0; i < 200 && log().find("association(s)") == std::string::npos; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::string log() const { return read_text(dir_ / "receiver.log"); }
  std::string err() const { return read_text(dir_ / "receiver.err"); }
  fs::path out() const { return dir_ / "out"; }

 private:
  fs::path dir_;
  int port_ = 0;
  pid_t pid_ = 0;
};

testing::CommandResult storescu(int port, const std::vector<fs::path>& files, const std::string& options = "") {
  std::string cmd = "storescu " + options + " -aec MRNAV 127.0.0.1 " + std::to_string(port);
  for (const fs::path& f : files) cmd += " " + quoted(f);
  return run_command(cmd);
}

struct Dataset {
  std::string study, series, sop, transfer_syntax;
  std::vector<std::string> elements;  // every element printed in full (pixels included)
};

// DCMTK's print of an element without what belongs to its encoding: sequence and item lengths
// (explicit or undefined), their delimiters, the byte-length column, the padding of the columns.
std::string values_only(const std::string& printed) {
  static const std::regex length_kind(" with (explicit|undefined) length"), length_column("# *(u/l|[0-9]+),"), spaces(" +");
  std::istringstream in(printed);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.find("DelimitationItem") != std::string::npos) continue;
    line = std::regex_replace(std::regex_replace(std::regex_replace(line, length_kind, ""), length_column, "#"), spaces, " ");
    out += line + "\n";
  }
  return out;
}

Dataset read_dataset(const fs::path& file) {
  DcmFileFormat ff;
  EXPECT_TRUE(ff.loadFile(file.c_str()).good()) << file;
  DcmDataset& ds = *ff.getDataset();
  Dataset d;
  OFString v;
  if (ds.findAndGetOFString(DCM_StudyInstanceUID, v).good()) d.study = v.c_str();
  if (ds.findAndGetOFString(DCM_SeriesInstanceUID, v).good()) d.series = v.c_str();
  if (ds.findAndGetOFString(DCM_SOPInstanceUID, v).good()) d.sop = v.c_str();
  d.transfer_syntax = DcmXfer(ds.getOriginalXfer()).getXferID();
  ds.loadAllDataIntoMemory();
  for (unsigned long i = 0; i < ds.card(); ++i) {
    DcmElement* e = ds.getElement(i);
    // DataSetTrailingPadding "has no meaning" (PS3.5 7.8) and DCMTK does not transmit it.
    if (e->getTag() == DCM_DataSetTrailingPadding) continue;
    std::ostringstream os;
    e->print(os);
    d.elements.push_back(values_only(os.str()));
  }
  return d;
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Every sent file is in OUT/<study>/<series>/<sop>.dcm with the same elements and transfer syntax.
void expect_received_identically(const std::vector<fs::path>& sent, const fs::path& out) {
  for (const fs::path& f : sent) {
    const Dataset a = read_dataset(f);
    const fs::path got = out / a.study / a.series / (a.sop + ".dcm");
    ASSERT_TRUE(fs::exists(got)) << f << " -> " << got;
    const Dataset b = read_dataset(got);
    // The transfer syntax it was sent in; storescu offers big endian only beside little endian in one context,
    // and the receiver prefers explicit little endian there: storescu converts (the values stay the same).
    EXPECT_EQ(a.transfer_syntax == UID_BigEndianExplicitTransferSyntax ? UID_LittleEndianExplicitTransferSyntax : a.transfer_syntax,
              b.transfer_syntax)
        << f;
    EXPECT_EQ(a.elements.size(), b.elements.size()) << f;
    for (std::size_t i = 0; i < std::min(a.elements.size(), b.elements.size()); ++i)
      if (a.elements[i] != b.elements[i]) {
        ADD_FAILURE() << f << ": element " << i << " differs:\n" << a.elements[i].substr(0, 300) << "\n" << b.elements[i].substr(0, 300);
        break;
      }
  }
}

TEST(DicomReceiveCli, StoresEveryInstanceOfTheRealFilesIdenticallyGroupedBySeries) {
  if (!have_storescu()) GTEST_SKIP() << "storescu (Debian package dcmtk) is not installed";
  MRNAV_REQUIRE_SHARED(triplane, "dicom/pydicom/MR2_localizer_triplane");
  MRNAV_REQUIRE_SHARED(radial, "dicom/pydicom/MR700_radial");
  MRNAV_REQUIRE_SHARED(echoes, "dicom/dcmstack/2D_16Echo_qT2");
  MRNAV_REQUIRE_SHARED(small, "dicom/pydicom/MR_small.dcm");
  MRNAV_REQUIRE_SHARED(oblique, "dicom/nibabel/csa_slice_norm.dcm");
  MRNAV_REQUIRE_SHARED(j2k, "dicom/nibabel/slicethickness_empty_string.dcm");
  const fs::path dir = testing::scratch_dir();
  Receiver rx(dir, "");
  ASSERT_GT(rx.port(), 0) << rx.err();

  std::vector<fs::path> first = files_in(triplane), radial_files = files_in(radial), echo_files;
  first.insert(first.end(), radial_files.begin(), radial_files.end());
  first.push_back(small);
  for (const fs::path& f : files_in(echoes))
    if (f.extension() == ".dcm") echo_files.push_back(f);
  ASSERT_EQ(first.size(), 15u);
  ASSERT_EQ(echo_files.size(), 7u);
  // Three associations: the pydicom files, the echoes, two nibabel files (a mosaic and JPEG 2000, stored
  // as they came although mrnav cannot decode the latter).
  for (const auto& batch : {first, echo_files, std::vector<fs::path>{oblique, j2k}}) {
    const auto r = storescu(rx.port(), batch, batch.size() == 2 ? "-xv" : "");  // -xv: offer JPEG 2000 lossless as well
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err << rx.err();
  }
  rx.stop();
  const std::string log = rx.log();
  EXPECT_NE(log.find("3 association(s) (0 refused), 24 instance(s) stored, 0 refused"), std::string::npos) << log << rx.err();

  std::vector<fs::path> all = first;
  all.insert(all.end(), echo_files.begin(), echo_files.end());
  all.push_back(oblique);
  all.push_back(j2k);
  expect_received_identically(all, rx.out());

  // Grouping: one folder and one series.json per SeriesInstanceUID, holding exactly that series' instances.
  std::map<std::string, std::size_t> expected;
  for (const fs::path& f : all) ++expected[read_dataset(f).series];
  std::map<std::string, std::size_t> got;
  std::size_t hidden = 0;
  for (const fs::path& f : files_in(rx.out())) {
    if (f.filename().string().front() == '.') ++hidden;
    if (f.filename() != "series.json") continue;
    const json s = json::parse(read_text(f));
    got[s.at("series_instance_uid").get<std::string>()] = s.at("instances").size();
    EXPECT_EQ(f.parent_path().filename().string(), s.at("series_instance_uid").get<std::string>());
    for (const json& i : s.at("instances")) {
      EXPECT_TRUE(fs::exists(f.parent_path() / i.at("file").get<std::string>()));
      EXPECT_GT(i.at("arrival_s").get<double>(), 1.6e9) << "wall-clock arrival time";
    }
    if (s.at("series_instance_uid") == read_dataset(echo_files.front()).series) {
      // mrnav's reader splits the multi-echo series by echo: TE 20 (with its gap: refused), TE 40, TE 60.
      EXPECT_EQ(s.at("volumes").size(), 3u) << s.dump(1);
      EXPECT_EQ(s.at("completed_by"), "end of association");
    }
  }
  EXPECT_EQ(got, expected);
  EXPECT_EQ(expected.size(), 8u) << "3 scout series, the radial one, MR_small, the echoes, 2 nibabel files";
  EXPECT_EQ(hidden, 0u) << "no temporary file is left";
}

TEST(DicomReceiveCli, EveryEncodingOfOneInstanceReadsBackTheSame) {
  if (!have_storescu()) GTEST_SKIP() << "storescu (Debian package dcmtk) is not installed";
  MRNAV_REQUIRE_SHARED(pydicom, "dicom/pydicom");
  // Same SOP instance in three transfer syntaxes: each one replaces the file, and reads back equal to what was sent.
  for (const char* name : {"MR_small_implicit.dcm", "MR_small_bigendian.dcm", "MR_small.dcm"}) {
    const fs::path dir = testing::scratch_dir() / name;
    fs::create_directories(dir);
    Receiver rx(dir, "");
    ASSERT_GT(rx.port(), 0) << rx.err();
    const auto r = storescu(rx.port(), {pydicom / name});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err << rx.err();
    rx.stop();
    expect_received_identically({pydicom / name}, rx.out());
  }
}

TEST(DicomReceiveCli, LocalisesASimulatedCapsuleSeriesOnArrival) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "rendering and localising the capsule volume through the ASan binary takes well over 5 s; the Release suite runs this test, "
                  "the receiving and refusals run under ASan";
#endif
  if (!have_storescu()) GTEST_SKIP() << "storescu (Debian package dcmtk) is not installed";
  const fs::path dir = testing::scratch_dir();
  std::mt19937 rng(4321);  // the scene of the localize CLI test: one capsule
  const auto scene = classify::random_scene(classify::default_scene_geometry(), 1, 3, rng);
  ASSERT_EQ(scene.capsules.size(), 1u);
  mri::write_dicom_series(classify::render_scene(scene, 3), dir / "series");
  Receiver rx(dir, "--localize");
  ASSERT_GT(rx.port(), 0) << rx.err();
  const auto r = storescu(rx.port(), files_in(dir / "series"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << rx.err();
  rx.stop();
  std::vector<json> series;
  for (const fs::path& f : files_in(rx.out()))
    if (f.filename() == "series.json") series.push_back(json::parse(read_text(f)));
  ASSERT_EQ(series.size(), 1u) << rx.log();
  EXPECT_EQ(series[0].at("instances").size(), files_in(dir / "series").size());
  ASSERT_EQ(series[0].at("volumes").size(), 1u);
  int capsules = 0;
  for (const json& o : series[0].at("volumes")[0].at("localization")) {
    if (o.at("class") != "capsule") continue;
    ++capsules;
    const Eigen::Vector3d c(o["centroid_mm"][0].get<double>(), o["centroid_mm"][1].get<double>(), o["centroid_mm"][2].get<double>());
    EXPECT_LT((c - scene.capsules[0].center_m * 1e3).norm(), 1.0) << o.dump();  // one voxel, as `mrnav localize` on the folder
  }
  EXPECT_EQ(capsules, 1) << series[0].dump(1);
  EXPECT_NE(rx.log().find("1 localised"), std::string::npos) << rx.log();
}

// DCMTK's own SCU, sending a C-STORE whose command names UIDs its dataset lacks (storescu refuses to send such files).
class RawStoreScu : public DcmSCU {
 public:
  Uint16 store(const std::string& sop_class, const std::string& sop, DcmDataset* ds, std::string& comment) {
    T_ASC_PresentationContextID pid = findPresentationContextID(sop_class.c_str(), UID_LittleEndianExplicitTransferSyntax);
    T_DIMSE_Message req{};
    req.CommandField = DIMSE_C_STORE_RQ;
    T_DIMSE_C_StoreRQ& s = req.msg.CStoreRQ;
    s.MessageID = ++message_id_;
    OFStandard::strlcpy(s.AffectedSOPClassUID, sop_class.c_str(), sizeof s.AffectedSOPClassUID);
    OFStandard::strlcpy(s.AffectedSOPInstanceUID, sop.c_str(), sizeof s.AffectedSOPInstanceUID);
    s.DataSetType = DIMSE_DATASET_PRESENT;
    s.Priority = DIMSE_PRIORITY_MEDIUM;
    if (sendDIMSEMessage(pid, &req, ds).bad()) return 0xFFFF;
    T_DIMSE_Message rsp{};
    DcmDataset* detail = nullptr;
    DcmDataset* command = nullptr;
    if (receiveDIMSECommand(&pid, &rsp, &detail, &command).bad()) return 0xFFFF;
    OFString v;
    for (DcmDataset* d : {detail, command})
      if (d && d->findAndGetOFString(DCM_ErrorComment, v).good()) comment = v.c_str();
    delete detail;
    delete command;
    return rsp.msg.CStoreRSP.DimseStatus;
  }

 private:
  Uint16 message_id_ = 0;
};

TEST(DicomReceiveCli, RefusesDatasetsWithoutSopOrSeriesUidsNamingTheReason) {
  MRNAV_REQUIRE_SHARED(small, "dicom/pydicom/MR_small.dcm");
  const fs::path dir = testing::scratch_dir();
  Receiver rx(dir, "");
  ASSERT_GT(rx.port(), 0) << rx.err();
  const Dataset original = read_dataset(small);

  RawStoreScu scu;
  scu.setAETitle("TESTSCU");
  scu.setPeerHostName("127.0.0.1");
  scu.setPeerPort(static_cast<Uint16>(rx.port()));
  scu.setPeerAETitle("MRNAV");
  OFList<OFString> ts;
  ts.push_back(UID_LittleEndianExplicitTransferSyntax);
  scu.addPresentationContext(UID_MRImageStorage, ts);
  ASSERT_TRUE(scu.initNetwork().good());
  ASSERT_TRUE(scu.negotiateAssociation().good()) << rx.err();
  struct Case {
    DcmTagKey removed;
    Uint16 status;
    const char* reason;
  };
  for (const Case& c : {Case{DCM_SOPInstanceUID, 0xC000, "no SOPInstanceUID"}, Case{DCM_SOPClassUID, 0xA900, "no SOPClassUID"},
                        Case{DCM_SeriesInstanceUID, 0xC000, "no SeriesInstanceUID"}}) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(small.c_str()).good());
    ff.getDataset()->findAndDeleteElement(c.removed);
    std::string comment;
    EXPECT_EQ(scu.store(UID_MRImageStorage, original.sop, ff.getDataset(), comment), c.status) << c.reason;
    EXPECT_NE(comment.find(c.reason), std::string::npos) << comment;
  }
  {  // and the intact dataset is stored on the same association
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(small.c_str()).good());
    std::string comment;
    EXPECT_EQ(scu.store(UID_MRImageStorage, original.sop, ff.getDataset(), comment), 0u) << comment;
  }
  scu.releaseAssociation();
  rx.stop();
  EXPECT_NE(rx.log().find("1 instance(s) stored, 3 refused"), std::string::npos) << rx.log() << rx.err();
  EXPECT_NE(rx.err().find("no SeriesInstanceUID (status 0xC000)"), std::string::npos) << rx.err();
  expect_received_identically({small}, rx.out());

  // A wrong called AE title is refused at association time.
  if (have_storescu()) {
    const fs::path dir2 = dir / "aet";
    fs::create_directories(dir2);
    Receiver rx2(dir2, "--aet OTHER");
    const auto r = storescu(rx2.port(), {small});
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE((r.out + r.err).find("Called AE Title Not Recognized"), std::string::npos) << r.out << r.err;
    rx2.stop();
    EXPECT_TRUE(files_in(rx2.out()).empty());
    EXPECT_NE(rx2.err().find("refused an association from AE \"STORESCU\" calling \"MRNAV\": called AE title not recognised"),
              std::string::npos)
        << rx2.err();
  }
}

// docs/dicom.md promises C-ECHO, and any storage SOP class: DCMTK keeps at most 128 entries in
// one presentation-context list, and the receiver once added 186 storage classes and then
// Verification, so echoscu and the 129th class on (Ultrasound, XA, VL Photographic) were refused.
TEST(DicomReceiveCli, AnswersEchoAndStoresEveryStorageClass) {
  if (!have_storescu()) GTEST_SKIP() << "storescu/echoscu (Debian package dcmtk) are not installed";
  MRNAV_REQUIRE_SHARED(small, "dicom/pydicom/MR_small.dcm");
  const fs::path dir = testing::scratch_dir();
  Receiver rx(dir, "");
  ASSERT_GT(rx.port(), 0) << rx.err();
  const auto echo = run_command("echoscu -aec MRNAV 127.0.0.1 " + std::to_string(rx.port()));
  EXPECT_EQ(echo.exit_code, 0) << echo.out << echo.err << rx.err();
  // The MR instance re-labelled as each class, with a new SOP instance UID each.
  std::vector<fs::path> files;
  for (const char* sop_class : {UID_UltrasoundImageStorage, UID_XRayAngiographicImageStorage, UID_VLPhotographicImageStorage,
                                UID_EnhancedMRImageStorage, UID_SecondaryCaptureImageStorage}) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(small.c_str()).good());
    char uid[100];
    ASSERT_TRUE(ff.getDataset()->putAndInsertString(DCM_SOPClassUID, sop_class).good());
    ASSERT_TRUE(ff.getDataset()->putAndInsertString(DCM_SOPInstanceUID, dcmGenerateUniqueIdentifier(uid)).good());
    ASSERT_TRUE(ff.getMetaInfo()->putAndInsertString(DCM_MediaStorageSOPClassUID, sop_class).good());
    ASSERT_TRUE(ff.getMetaInfo()->putAndInsertString(DCM_MediaStorageSOPInstanceUID, uid).good());
    files.push_back(dir / (std::string(sop_class) + ".dcm"));
    ASSERT_TRUE(ff.saveFile(files.back().c_str()).good());
  }
  const auto r = storescu(rx.port(), files, "-R");  // -R: propose only the classes of these files
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err << rx.err();
  rx.stop();
  EXPECT_NE(rx.log().find("2 association(s) (0 refused), 5 instance(s) stored, 0 refused"), std::string::npos) << rx.log() << rx.err();
}

// Issue 25: the receiver served one association at a time with a listen backlog of 4, so 200
// idle connections kept storescu out for 20 s and more. Now they wait beside it, the SCU that
// speaks is served, the silent ones are closed, and the receiver's memory does not grow with them.
TEST(DicomReceiveCli, IdleConnectionsDoNotLockOutARealScu) {
  if (!have_storescu()) GTEST_SKIP() << "echoscu (Debian package dcmtk) is not installed";
  const fs::path dir = testing::scratch_dir();
  Receiver rx(dir, "");
  ASSERT_GT(rx.port(), 0) << rx.err();
  const long before_kib = testing::resident_kib(rx.pid());
  std::size_t opened = 0;
  {
    testing::IdleConnections idle(rx.port(), 200);
    opened = idle.size();
    const auto echo = run_command("echoscu -to 10 -aec MRNAV 127.0.0.1 " + std::to_string(rx.port()));
    EXPECT_EQ(echo.exit_code, 0) << echo.out << echo.err << rx.err();
    const long during_kib = testing::resident_kib(rx.pid());
    std::printf("dicom-receive resident memory: %ld KiB before, %ld KiB with %zu idle connections\n", before_kib, during_kib, opened);
    EXPECT_LT(during_kib, before_kib + 8 * 1024) << "memory grew with idle connections";
  }
  EXPECT_EQ(opened, 200u);
  rx.stop();
  std::smatch m;
  const std::string log = rx.log();
  static const std::regex summary(R"re(1 association\(s\) \(0 refused\).* ([0-9]+) silent connection)re");
  ASSERT_TRUE(std::regex_search(log, m, summary)) << log;
  EXPECT_GE(std::stoul(m[1]), 200u - 64u) << log;  // 64: the receiver's bound on waiting connections
}

TEST(DicomReceiveCli, BadOptionsExit2NamingThem) {
  const fs::path dir = testing::scratch_dir();
  std::ofstream(dir / "a-file") << "x";
  struct Case {
    std::string args, names;
  };
  for (const Case& c : {Case{"--port 70000 --out " + quoted(dir / "o1"), "--port"},
                        Case{"--port 0 --out " + quoted(dir / "a-file"), "--out"},
                        Case{"--port 0 --out " + quoted(dir / "no" / "such" / "parent"), "--out"},
                        Case{"--port 0 --aet WAY_TOO_LONG_AE_TITLE --out " + quoted(dir / "o2"), "--aet"},
                        Case{"--port abc", "--port"}}) {
    const auto r = run_command(mrnav_cmd("dicom-receive " + c.args));
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "no"));
}

}  // namespace
}  // namespace mrnav
