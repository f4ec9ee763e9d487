plantnerf_add_library(NAME plantnerf_util
  SRCS
    available_cpus.cc
    check.cc
    duration.cc
    file.cc
    lock_file.cc
    install_paths.cc
    json.cc
    logging.cc
    progress.cc
    rng.cc
    threads.cc
  DEPS fmt::fmt nlohmann_json::nlohmann_json Eigen3::Eigen Threads::Threads)
