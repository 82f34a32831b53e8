#include "control/dicom_receiver.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <utility>

#include "control/waiting_clients.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/utf8.hpp"

// DCMTK after the project's headers: its osconfig.h must come first among its own.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <dcmtk/dcmdata/dcxfer.h>
#include <dcmtk/dcmnet/dul.h>
#include <dcmtk/dcmnet/scp.h>
#include <dcmtk/oflog/oflog.h>

namespace mrnav::control {
namespace fs = std::filesystem;
namespace {

double wall_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// UIDs become folder and file names: only what a UID may hold (PS3.5 9.1), so no name can climb out of OUT.
bool is_uid(const std::string& s) {
  if (s.empty() || s.size() > 64 || s.front() == '.' || s.back() == '.') return false;
  for (char c : s)
    if ((c < '0' || c > '9') && c != '.') return false;
  return s.find("..") == std::string::npos;
}

std::string text(DcmItem& item, const DcmTagKey& tag) {
  OFString v;
  if (item.findAndGetOFStringArray(tag, v).bad()) return {};
  std::string s = valid_utf8(v.c_str());  // names go into series.json; the stored file keeps its own bytes
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();  // UIDs padded with NUL, text with spaces
  while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  return s;
}

int integer(DcmItem& item, const DcmTagKey& tag, int fallback) {
  const std::string s = text(item, tag);
  try {
    return s.empty() ? fallback : std::stoi(s);
  } catch (const std::exception&) {
    return fallback;
  }
}

struct Outcome {
  Uint16 status = STATUS_Success;
  std::string error;  // empty when stored
};

}  // namespace

struct DicomReceiver::Impl {
  struct SeriesState {
    ReceivedSeries series;
    std::map<std::string, std::size_t> index_of;  // SOP instance UID -> position in series.instances
    int images_in_acquisition = 0;
    bool dirty = false;  // instances arrived since it was last handed on
  };

  DicomReceiverOptions options;
  SeriesHandler on_series;
  igtl::WaitingClients listener;
  DicomReceiverStats stats;
  std::map<std::string, SeriesState> series;
  std::vector<std::pair<std::string, std::string>> ready;  // (series UID, completed by), handed on after the response

  Impl(DicomReceiverOptions o, SeriesHandler h) : options(std::move(o)), on_series(std::move(h)), listener(options.bind_host, options.port) {}

  Outcome store(const T_DIMSE_C_StoreRQ& req, DcmFileFormat& file, const std::string& calling_ae) {
    DcmDataset& ds = *file.getDataset();
    if (ds.isEmpty()) return {STATUS_STORE_Error_CannotUnderstand, "empty dataset"};
    const std::string sop_class = text(ds, DCM_SOPClassUID), sop = text(ds, DCM_SOPInstanceUID);
    if (sop_class.empty()) return {STATUS_STORE_Error_DataSetDoesNotMatchSOPClass, "no SOPClassUID in the dataset"};
    if (sop_class != req.AffectedSOPClassUID)
      return {STATUS_STORE_Error_DataSetDoesNotMatchSOPClass, "SOPClassUID differs from the request's"};
    if (sop.empty()) return {STATUS_STORE_Error_CannotUnderstand, "no SOPInstanceUID in the dataset"};
    if (sop != req.AffectedSOPInstanceUID) return {STATUS_STORE_Error_CannotUnderstand, "SOPInstanceUID differs from the request's"};
    const std::string series_uid = text(ds, DCM_SeriesInstanceUID);
    if (series_uid.empty()) return {STATUS_STORE_Error_CannotUnderstand, "no SeriesInstanceUID"};
    std::string study_uid = text(ds, DCM_StudyInstanceUID);
    if (!is_uid(sop) || !is_uid(series_uid) || !(study_uid.empty() || is_uid(study_uid)))
      return {STATUS_STORE_Error_CannotUnderstand, "a UID that is not [0-9.]{1,64}"};
    if (study_uid.empty()) study_uid = "no-study-uid";

    const fs::path folder = options.out_dir / study_uid / series_uid;
    const fs::path final_file = folder / (sop + ".dcm");
    const fs::path part = folder / ("." + sop + ".part-" + std::to_string(::getpid()));
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) return {STATUS_STORE_Refused_OutOfResources, "cannot create the series folder"};
    // The transfer syntax it came in (EXS_Unknown: the dataset's own), a fresh meta header.
    const OFCondition saved = file.saveFile(part.c_str(), EXS_Unknown);
    if (saved.bad()) {
      fs::remove(part, ec);
      return {STATUS_STORE_Refused_OutOfResources, std::string("cannot write: ") + saved.text()};
    }
    fs::rename(part, final_file, ec);
    if (ec) {
      fs::remove(part, ec);
      return {STATUS_STORE_Refused_OutOfResources, "cannot rename into place"};
    }

    SeriesState& st = series[series_uid];
    ReceivedSeries& s = st.series;
    if (s.series_uid.empty()) {
      s.study_uid = study_uid;
      s.series_uid = series_uid;
      s.folder = folder;
    }
    s.modality = text(ds, DCM_Modality);
    s.description = text(ds, DCM_SeriesDescription);
    s.series_number = integer(ds, DCM_SeriesNumber, 0);
    s.calling_ae = calling_ae;
    ReceivedInstance inst;
    inst.sop_class_uid = sop_class;
    inst.sop_instance_uid = sop;
    inst.transfer_syntax_uid = DcmXfer(ds.getOriginalXfer()).getXferID();
    inst.file = final_file;
    inst.instance_number = integer(ds, DCM_InstanceNumber, 0);
    inst.frames = integer(ds, DCM_NumberOfFrames, 1);
    inst.acquisition_datetime = text(ds, DCM_AcquisitionDateTime);
    if (inst.acquisition_datetime.empty()) {
      const std::string d = text(ds, DCM_AcquisitionDate), t = text(ds, DCM_AcquisitionTime);
      if (!d.empty() || !t.empty()) inst.acquisition_datetime = d + t;
    }
    inst.arrival_s = wall_s();
    if (const auto it = st.index_of.find(sop); it != st.index_of.end()) {
      s.instances[it->second] = std::move(inst);  // the same instance again: it replaces the file and the entry
    } else {
      st.index_of[sop] = s.instances.size();
      s.instances.push_back(std::move(inst));
    }
    st.images_in_acquisition = integer(ds, DCM_ImagesInAcquisition, st.images_in_acquisition);
    st.dirty = true;
    ++stats.stored;
    if (s.instances.back().frames > 1) ready.emplace_back(series_uid, "multi-frame instance");
    else if (st.images_in_acquisition > 0 && s.instances.size() == static_cast<std::size_t>(st.images_in_acquisition))
      ready.emplace_back(series_uid, "ImagesInAcquisition");
    return {};
  }

  void hand_on(SeriesState& st, const std::string& completed_by) {
    if (!st.dirty) return;
    st.dirty = false;
    st.series.completed_by = completed_by;
    ++stats.series_handed_on;
    if (!on_series) return;
    try {
      on_series(st.series);
    } catch (const std::exception& e) {  // the receiver keeps serving; the handler's failure is its own
      std::fprintf(stderr, "dicom-receive: handing on series %s failed: %s\n", st.series.series_uid.c_str(), e.what());
    }
  }

  void hand_on_ready() {
    for (const auto& [uid, why] : std::exchange(ready, {})) hand_on(series.at(uid), why);
  }

  void hand_on_rest() {
    hand_on_ready();
    for (auto& [uid, st] : series) hand_on(st, "end of association");
  }
};

namespace {

// One association on the socket handed over (dcmExternalSocketHandle), then listen() returns.
class StoreScp : public DcmSCP {
 public:
  explicit StoreScp(DicomReceiver::Impl& r) : r_(r) {
    // Verification here; the storage classes in notifyAssociationRequest, as the SCU proposes
    // them: DCMTK keeps at most 128 entries in one presentation-context list, and there are
    // more storage SOP classes than that (the 129th on were silently not accepted).
    setEnableVerification();
    setPort(static_cast<Uint16>(r.listener.port()));
    setAETitle(r.options.ae_title.c_str());
    const auto t = static_cast<Uint32>(std::max(1.0, r.options.timeout_s));
    setACSETimeout(t);
    setDIMSEBlockingMode(DIMSE_NONBLOCKING);
    setDIMSETimeout(t);
  }

 protected:
  OFCondition handleIncomingCommand(T_DIMSE_Message* msg, const DcmPresentationContextInfo& pres) override {
    if (msg == nullptr || msg->CommandField != DIMSE_C_STORE_RQ) return DcmSCP::handleIncomingCommand(msg, pres);
    T_DIMSE_C_StoreRQ& req = msg->msg.CStoreRQ;
    DcmFileFormat file;
    DcmDataset* ds = file.getDataset();
    OFCondition c = receiveSTORERequest(req, pres.presentationContextID, ds);
    if (c.bad()) {
      if (c == DIMSE_OUTOFRESOURCES) sendSTOREResponse(pres.presentationContextID, req, STATUS_STORE_Refused_OutOfResources);
      return c;
    }
    const Outcome o = r_.store(req, file, getPeerAETitle().c_str());
    if (o.error.empty()) {
      c = sendSTOREResponse(pres.presentationContextID, req, STATUS_Success);
    } else {
      ++r_.stats.rejected;
      char status[8];
      std::snprintf(status, sizeof status, "0x%04X", o.status);
      std::fprintf(stderr, "dicom-receive: refused SOP instance \"%s\" from AE \"%s\": %s (status %s)\n", req.AffectedSOPInstanceUID,
                   getPeerAETitle().c_str(), o.error.c_str(), status);
      DcmDataset detail;  // merged into the response command: the SCU sees the reason
      detail.putAndInsertString(DCM_ErrorComment, o.error.substr(0, 64).c_str());
      c = sendSTOREResponse(pres.presentationContextID, req.MessageID, req.AffectedSOPClassUID, req.AffectedSOPInstanceUID, o.status,
                            &detail);
    }
    r_.hand_on_ready();  // after the response: the SCU is not kept waiting by the handler
    return c;
  }
  void notifyAssociationRequest(const T_ASC_Parameters& params, DcmSCPActionType& desired) override {
    calling_ae_ = params.DULparams.callingAPTitle;
    auto* p = const_cast<T_ASC_Parameters*>(&params);  // DCMTK's getters take a non-const pointer and only read
    const OFList<OFString> syntaxes = transfer_syntaxes();
    std::set<std::string> added;
    for (int i = 0; i < ASC_countPresentationContexts(p); ++i) {
      T_ASC_PresentationContext pc;
      if (ASC_getPresentationContext(p, i, &pc).bad()) continue;
      const std::string sop = pc.abstractSyntax;
      if (!dcmIsaStorageSOPClassUID(sop.c_str(), ESSC_All) || !added.insert(sop).second) continue;
      if (addPresentationContext(sop.c_str(), syntaxes).bad())
        std::fprintf(stderr, "dicom-receive: cannot offer storage class %s to AE \"%s\"\n", sop.c_str(), params.DULparams.callingAPTitle);
    }
    DcmSCP::notifyAssociationRequest(params, desired);
  }
  void refuseAssociation(const DcmRefuseReasonType reason) override {
    ++r_.stats.associations_refused;
    std::fprintf(stderr, "dicom-receive: refused an association from AE \"%s\" calling \"%s\": %s\n", calling_ae_.c_str(),
                 called_ae_.c_str(), refusal_reason(reason));
    DcmSCP::refuseAssociation(reason);
  }
  OFBool checkCalledAETitleAccepted(const OFString& called) override {
    called_ae_ = called.c_str();
    return called == r_.options.ae_title.c_str();
  }
  OFBool stopAfterCurrentAssociation() override { return OFTrue; }

 private:
  static OFList<OFString> transfer_syntaxes() {
    OFList<OFString> l;  // preference order when an SCU offers several in one context: the uncompressed first
    for (const char* uid :
         {UID_LittleEndianExplicitTransferSyntax, UID_LittleEndianImplicitTransferSyntax, UID_BigEndianExplicitTransferSyntax,
          UID_DeflatedExplicitVRLittleEndianTransferSyntax, UID_JPEGProcess14SV1TransferSyntax, UID_JPEGProcess14TransferSyntax,
          UID_JPEGProcess1TransferSyntax, UID_JPEGProcess2_4TransferSyntax, UID_JPEGLSLosslessTransferSyntax,
          UID_JPEGLSLossyTransferSyntax, UID_RLELosslessTransferSyntax, UID_JPEG2000LosslessOnlyTransferSyntax,
          UID_JPEG2000TransferSyntax})
      l.push_back(uid);
    return l;
  }
  static const char* refusal_reason(DcmRefuseReasonType reason) {
    switch (reason) {
      case DCMSCP_CALLED_AE_TITLE_NOT_RECOGNIZED: return "called AE title not recognised (see --aet)";
      case DCMSCP_CALLING_AE_TITLE_NOT_RECOGNIZED: return "calling AE title not recognised";
      case DCMSCP_NO_PRESENTATION_CONTEXTS: return "no acceptable presentation context (SOP class or transfer syntax)";
      case DCMSCP_BAD_APPLICATION_CONTEXT_NAME: return "not the DICOM application context";
      case DCMSCP_CALLING_HOST_NOT_ALLOWED: return "calling host not allowed";
      case DCMSCP_NO_IMPLEMENTATION_CLASS_UID: return "no implementation class UID";
      case DCMSCP_TOO_MANY_ASSOCIATIONS: return "too many associations";
      default: return "internal error";
    }
  }
  DicomReceiver::Impl& r_;
  std::string calling_ae_, called_ae_;
};

}  // namespace

DicomReceiver::DicomReceiver(DicomReceiverOptions o, SeriesHandler on_series) {
  if (o.port < 0 || o.port > 65535) throw Error(ErrorCode::kInvalidInput, "--port: " + std::to_string(o.port) + " is outside 0..65535");
  if (o.ae_title.empty() || o.ae_title.size() > 16 || o.ae_title.find_first_of("\\") != std::string::npos ||
      o.ae_title.find_first_not_of(' ') == std::string::npos)
    throw Error(ErrorCode::kInvalidInput, "--aet: \"" + o.ae_title + "\" is not an AE title (1-16 characters, no backslash)");
  for (char c : o.ae_title)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e)
      throw Error(ErrorCode::kInvalidInput, "--aet: a control character in the AE title");
  if (!(o.timeout_s > 0.0)) throw Error(ErrorCode::kInvalidInput, "--timeout-s: must be positive");
  std::error_code ec;
  const bool make_out = !fs::exists(o.out_dir, ec);  // a new folder is made (after binding); its parent must be there
  const fs::path must_write = make_out ? (o.out_dir.has_parent_path() ? o.out_dir.parent_path() : fs::path(".")) : o.out_dir;
  if (!fs::is_directory(must_write, ec))
    throw Error(ErrorCode::kInvalidInput, "--out: " + must_write.string() + (make_out ? " does not exist" : " is not a folder"));
  if (::access(must_write.c_str(), W_OK | X_OK) != 0) throw Error(ErrorCode::kInvalidInput, "--out: " + must_write.string() + " is not writable");
  // DCMTK logs every association and C-STORE at its INFO level: only with mrnav -v.
  OFLog::configure(log::level() >= log::Level::kDebug  ? OFLogger::DEBUG_LOG_LEVEL
                   : log::level() >= log::Level::kInfo ? OFLogger::INFO_LOG_LEVEL
                                                        : OFLogger::WARN_LOG_LEVEL);
  const fs::path out = o.out_dir;
  impl_ = std::make_unique<Impl>(std::move(o), std::move(on_series));
  if (make_out && !fs::create_directory(out, ec) && ec)
    throw Error(ErrorCode::kInvalidInput, "--out: cannot create " + out.string() + ": " + ec.message());
}

DicomReceiver::~DicomReceiver() = default;

int DicomReceiver::port() const { return impl_->listener.port(); }

DicomReceiverStats DicomReceiver::stats() const {
  DicomReceiverStats s = impl_->stats;
  s.silent_closed = impl_->listener.stats().never_spoke();
  return s;
}

void DicomReceiver::serve() {
  Impl& r = *impl_;
  while (!stop_.load() && (r.options.max_associations == 0 || r.stats.associations < r.options.max_associations)) {
    std::optional<igtl::Connection> c = r.listener.next(0.2);
    if (!c) continue;
    // DCMTK takes the socket as its external connection and closes it when the association ends.
    dcmExternalSocketHandle.set(c->release());
    {
      StoreScp scp(r);
      const OFCondition cond = scp.listen();
      if (cond.bad() && cond != NET_EC_StopAfterAssociation)
        std::fprintf(stderr, "dicom-receive: association ended with: %s\n", cond.text());
    }
    dcmExternalSocketHandle.set(-1);
    ++r.stats.associations;
    r.hand_on_rest();
  }
}

}  // namespace mrnav::control
