#pragma once
// A DICOM storage SCP (DCMTK's DcmSCP): accepts C-ECHO and C-STORE of every
// storage SOP class from any SCU that calls our AE title, writes each instance
// atomically as OUT/<StudyInstanceUID>/<SeriesInstanceUID>/<SOPInstanceUID>.dcm
// (received into memory, saved under a hidden temporary name in the same folder,
// renamed into place: nothing half-written is ever visible), groups instances into
// series as they arrive and hands each complete series to a callback.
//
// A series is complete (and handed on) when
//   - a multi-frame instance arrived (one instance is a whole volume),
//   - as many instances as its ImagesInAcquisition (0020,1002) say arrived, or
//   - the association that delivered instances of it ended.
// More instances of a series in a later association hand it on again, with all
// of them. Instances are refused with a DIMSE status naming the reason (and a
// line on stderr): no or mismatching SOP Class/Instance UID (0xA900 / 0xC000),
// no SeriesInstanceUID, UIDs that are not [0-9.]{1,64} (they become path names),
// an empty dataset (0xC000), a file that cannot be written (0xA700).
//
// DCMTK 3.6.7's DcmSCP listens on every interface; to bind 127.0.0.1 (the default)
// mrnav listens itself and hands each accepted connection to DcmSCP as its external
// socket (the inetd mode of dcmnet). Associations are served one at a time, the
// first client that speaks first: connections that stay silent are closed meanwhile
// (control/waiting_clients.hpp), so idle ones cannot lock a real SCU out.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mrnav::control {

struct DicomReceiverOptions {
  std::string bind_host = "127.0.0.1";
  int port = 11112;             // 0: any free port (see DicomReceiver::port())
  std::string ae_title = "MRNAV";
  std::filesystem::path out_dir;  // a writable folder, or a new one in a writable folder (made once bound)
  std::size_t max_associations = 0;  // 0: serve until stop()
  double timeout_s = 30.0;           // a peer silent this long within an association is dropped (ACSE/DIMSE)
};

struct ReceivedInstance {
  std::string sop_class_uid, sop_instance_uid, transfer_syntax_uid;
  std::filesystem::path file;
  int instance_number = 0;
  int frames = 1;
  std::string acquisition_datetime;  // as sent (AcquisitionDateTime, or AcquisitionDate + AcquisitionTime), may be empty
  double arrival_s = 0.0;            // wall clock, seconds since the epoch, when the instance was on disk
};

struct ReceivedSeries {
  std::string study_uid, series_uid, modality, description, calling_ae;
  int series_number = 0;
  std::filesystem::path folder;
  std::vector<ReceivedInstance> instances;  // in order of arrival
  std::string completed_by;                 // "multi-frame instance", "ImagesInAcquisition", "end of association"
};

struct DicomReceiverStats {
  std::size_t associations = 0, stored = 0, rejected = 0, series_handed_on = 0;
  std::size_t associations_refused = 0;  // at negotiation: unknown AE title, no acceptable context, ...
  std::size_t silent_closed = 0;         // connections that never spoke (control/waiting_clients.hpp)
};

class DicomReceiver {
 public:
  using SeriesHandler = std::function<void(const ReceivedSeries&)>;

  // Checks the options (kInvalidInput naming the option: port range, AE title, output folder) and binds
  // (kUnavailable naming the address when it cannot).
  DicomReceiver(DicomReceiverOptions options, SeriesHandler on_series = {});
  ~DicomReceiver();
  DicomReceiver(const DicomReceiver&) = delete;
  DicomReceiver& operator=(const DicomReceiver&) = delete;

  int port() const;
  // Serves associations until max_associations were served or stop() was called (checked between
  // associations, at least every 0.2 s while idle).
  void serve();
  // Async-signal-safe.
  void stop() { stop_.store(true); }
  DicomReceiverStats stats() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> stop_{false};
};

}  // namespace mrnav::control
