mrnav_module(control
  SOURCES kalman_tracker.cpp pi_controller.cpp waypoint_follower.cpp gradient_limiter.cpp scheduler.cpp watchdog.cpp
    navigator_config.cpp navigator.cpp
  LINKS PUBLIC mrnav::mri mrnav::core)
