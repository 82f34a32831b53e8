mrnav_module(control
  SOURCES kalman_tracker.cpp pi_controller.cpp waypoint_follower.cpp gradient_limiter.cpp scheduler.cpp watchdog.cpp
    navigator_config.cpp navigator.cpp projection_tracking.cpp
  LINKS PUBLIC mrnav::mri mrnav::core)
# OpenIGTLink (issue 7): the codec, the TCP link and the mri::Scanner adapter over it.
target_sources(mrnav_control PRIVATE igtl_message.cpp igtl_types.cpp igtl_connection.cpp igtl_protocol.cpp igtl_scanner.cpp
  igtl_scanner_server.cpp frame_allocator.cpp waiting_clients.cpp)
# The DICOM storage receiver (issue 7): DCMTK's DcmSCP behind mrnav's own listener.
target_sources(mrnav_control PRIVATE dicom_receiver.cpp)
target_link_libraries(mrnav_control PRIVATE mrnav::dcmtk DCMTK::dcmnet)
# Scan planes PLANE_0..2 (issue 7): snapping on the scanner side, slice following on the client side.
target_sources(mrnav_control PRIVATE igtl_plane.cpp)
