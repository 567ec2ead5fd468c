oakink_add_module(core SOURCES errors.cpp files.cpp md5.cpp progress.cpp DEPS Eigen3::Eigen Threads::Threads
  PACKAGES "Eigen3 3.3 NO_MODULE" "Threads")
target_include_directories(oakink_core PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
