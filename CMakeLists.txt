cmake_minimum_required(VERSION 3.22)
project(motopt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
add_compile_options(-Wall -Wextra)

option(MOTOPT_BUILD_TESTS "Build tests and benchmarks" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
# Ipopt 3.11 ships no CMake config; pkg-config gives /usr/include/coin.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# SCOTCH, which orders MUMPS's KKT matrix (mumps_pivot_order 3): motopt restarts its random generator
# before each Ipopt run (src/solver/solve.cpp). The same libscotch-7.0.so that MUMPS loads.
find_path(SCOTCH_INCLUDE_DIR scotch.h PATH_SUFFIXES scotch REQUIRED)
find_library(SCOTCH_LIBRARY scotch REQUIRED)
# The strict URDF check (src/model/urdf_check.cpp); urdfdom itself parses with TinyXML 1.
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
# Boost.Random (the study samplers' generators and Sobol sequence) and Boost.Tokenizer (CSV), headers only.
find_package(Boost 1.74 REQUIRED)
# yaml-cpp: motopt export --format joint-trajectory (src/export/formats/joint_trajectory.cpp).
find_package(yaml-cpp REQUIRED)

# Version and git commit baked into the binary (part of every case's hash).
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE MOTOPT_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT MOTOPT_GIT_COMMIT)
  set(MOTOPT_GIT_COMMIT "unknown")
endif()
configure_file(src/version.hpp.in ${CMAKE_BINARY_DIR}/generated/motopt/version.hpp @ONLY)

# MPI (`motopt run --mpi`, src/study/executors/mpi.cpp): used when found; without it motopt
# builds and runs the same, and --mpi says it was built without (executors/mpi_unavailable.cpp).
option(MOTOPT_MPI "Build the MPI executor when MPI is found" ON)
if(MOTOPT_MPI)
  enable_language(C)  # FindMPI's C component needs the C compiler
  find_package(MPI COMPONENTS C)
endif()

file(GLOB MOTOPT_LIB_SOURCES CONFIGURE_DEPENDS
     src/model/*.cpp src/dynamics/*.cpp src/trajectory/*.cpp src/problem/*.cpp
     src/problem/constraints/*.cpp src/problem/criteria/*.cpp
     src/solver/*.cpp src/study/*.cpp src/study/designs/*.cpp src/study/executors/*.cpp src/store/*.cpp
     src/export/*.cpp src/export/formats/*.cpp src/viewer/*.cpp)

# The page of `motopt view` (src/viewer): src/viewer/web bundled by esbuild (node, and the npm
# packages `npm ci` installs in src/viewer/web/node_modules), its text compiled into motopt. Without
# them motopt builds the same and `motopt view` says how to get the page. The glob makes a build
# after `npm ci` configure again.
set(MOTOPT_VIEWER_WEB ${CMAKE_SOURCE_DIR}/src/viewer/web)
file(GLOB MOTOPT_VIEWER_MODULES CONFIGURE_DEPENDS ${MOTOPT_VIEWER_WEB}/node_modules/.package-lock.json)
find_program(NODE_EXECUTABLE NAMES node nodejs)
if(MOTOPT_VIEWER_MODULES AND NODE_EXECUTABLE AND EXISTS ${MOTOPT_VIEWER_WEB}/build.mjs)
  set(MOTOPT_VIEWER_OUT ${CMAKE_BINARY_DIR}/viewer)
  file(GLOB_RECURSE MOTOPT_VIEWER_WEB_SOURCES CONFIGURE_DEPENDS ${MOTOPT_VIEWER_WEB}/src/*)
  add_custom_command(
    OUTPUT ${MOTOPT_VIEWER_OUT}/viewer.js ${MOTOPT_VIEWER_OUT}/viewer.css
    COMMAND ${NODE_EXECUTABLE} ${MOTOPT_VIEWER_WEB}/build.mjs ${MOTOPT_VIEWER_OUT}
    DEPENDS ${MOTOPT_VIEWER_WEB}/build.mjs ${MOTOPT_VIEWER_WEB}/package-lock.json ${MOTOPT_VIEWER_WEB_SOURCES}
    WORKING_DIRECTORY ${MOTOPT_VIEWER_WEB}
    COMMENT "viewer: bundling src/viewer/web (esbuild)")
  add_custom_command(
    OUTPUT ${CMAKE_BINARY_DIR}/generated/viewer_bundle.cpp
    COMMAND ${CMAKE_COMMAND} -DJS=${MOTOPT_VIEWER_OUT}/viewer.js -DCSS=${MOTOPT_VIEWER_OUT}/viewer.css
            -DOUT=${CMAKE_BINARY_DIR}/generated/viewer_bundle.cpp -P ${CMAKE_SOURCE_DIR}/src/viewer/embed_bundle.cmake
    DEPENDS ${MOTOPT_VIEWER_OUT}/viewer.js ${MOTOPT_VIEWER_OUT}/viewer.css ${CMAKE_SOURCE_DIR}/src/viewer/embed_bundle.cmake
    COMMENT "viewer: embedding viewer.js and viewer.css")
  list(REMOVE_ITEM MOTOPT_LIB_SOURCES ${CMAKE_SOURCE_DIR}/src/viewer/bundle_unavailable.cpp)
  list(APPEND MOTOPT_LIB_SOURCES ${CMAKE_BINARY_DIR}/generated/viewer_bundle.cpp)
  # Only this file differs with and without the page (viewer::have_bundle() says which at run
  # time), so `npm ci` recompiles nothing else.
  set_source_files_properties(${CMAKE_BINARY_DIR}/generated/viewer_bundle.cpp PROPERTIES COMPILE_DEFINITIONS MOTOPT_HAVE_VIEWER=1)
  message(STATUS "motopt: the viewer's page, bundled with ${NODE_EXECUTABLE}")
else()
  message(STATUS "motopt: no src/viewer/web/node_modules or no node: built without the viewer's page "
                 "(motopt view says so; ./setup.sh deps runs npm ci)")
endif()
if(MPI_C_FOUND)
  list(REMOVE_ITEM MOTOPT_LIB_SOURCES ${CMAKE_SOURCE_DIR}/src/study/executors/mpi_unavailable.cpp)
else()
  list(REMOVE_ITEM MOTOPT_LIB_SOURCES ${CMAKE_SOURCE_DIR}/src/study/executors/mpi.cpp)
endif()
add_library(motopt_lib STATIC ${MOTOPT_LIB_SOURCES})
target_include_directories(motopt_lib PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(motopt_lib PUBLIC Eigen3::Eigen ${urdfdom_LIBRARIES} tomlplusplus::tomlplusplus
                      OpenMP::OpenMP_CXX SQLite::SQLite3 PkgConfig::IPOPT PkgConfig::TINYXML2 nlohmann_json::nlohmann_json xxhash Boost::headers
                      yaml-cpp ${SCOTCH_LIBRARY})
target_include_directories(motopt_lib PUBLIC ${urdfdom_INCLUDE_DIRS})
target_include_directories(motopt_lib PRIVATE ${SCOTCH_INCLUDE_DIR})
# EIGEN_DONT_PARALLELIZE: with OpenMP on, Eigen would run its matrix products on all cores by
# itself; motopt chooses its threads (solver.threads, the runner's jobs), and Eigen's own threads
# made two concurrent one-thread solves 10× slower (busy-waiting OpenMP teams on 2 cores).
target_compile_definitions(motopt_lib PUBLIC MOTOPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" EIGEN_DONT_PARALLELIZE)
if(MPI_C_FOUND)
  target_link_libraries(motopt_lib PRIVATE MPI::MPI_C)
  target_compile_definitions(motopt_lib PUBLIC MOTOPT_HAVE_MPI=1)
  message(STATUS "motopt: the MPI executor, MPI ${MPI_C_VERSION}")
elseif(MOTOPT_MPI)
  message(STATUS "motopt: no MPI found: built without the MPI executor (run --mpi says so)")
else()
  message(STATUS "motopt: MOTOPT_MPI=OFF: built without the MPI executor (run --mpi says so)")
endif()

file(GLOB MOTOPT_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(motopt-core ${MOTOPT_CLI_SOURCES})
target_link_libraries(motopt-core PRIVATE motopt_lib CLI11::CLI11)
# `motopt` is a static launcher that holds SIGINT/SIGTERM from its first instruction and execs
# motopt-core beside it (src/cli/launcher/main.cpp): a stop is never lost in the core's start-up.
add_executable(motopt src/cli/launcher/main.cpp)
target_link_options(motopt PRIVATE -static)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_link_options(motopt PRIVATE -Wl,-e,motopt_entry)
endif()
add_dependencies(motopt motopt-core)

if(MOTOPT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
