# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
project(coseg VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COSEG_BUILD_TESTS "Build the test suite" ON)
option(COSEG_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(COSEG_BUILD_PYTHON "Build the Python module (pybind11)" ON)
# libFuzzer targets (fuzz/, docs/robustness.md): clang only; every library
# is then built with coverage, ASan and UBSan (`make fuzz`).
option(COSEG_BUILD_FUZZ "Build the libFuzzer targets (needs clang, e.g. CMAKE_CXX_COMPILER=clang++-14)" OFF)
# Debian's interpreter, whose numpy the module is for (docs/python.md); a
# pyenv or venv python3 earlier on PATH is not the target.
set(COSEG_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter the module is built for")
set(COSEG_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where the Python module installs, relative to the prefix (Debian's python3 reads /usr/lib/python3/dist-packages)")

# Static libraries that a shared object (the Python module, a user's plugin)
# can link.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)

# Dependencies: Debian packages only, found here; nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Spectra REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MAXFLOW REQUIRED IMPORTED_TARGET maxflow)
# The labeling page's HTTP server (`coseg label`, src/label).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(COSEG_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "COSEG_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage for libFuzzer and the sanitizers in every library; assertions
  # (Eigen's index checks among them) stay on. The targets add libFuzzer's
  # main at link time (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only -UNDEBUG)
  add_link_options(-fsanitize=address,undefined)
endif()

# One static library per pipeline stage (src/<stage>/*.cpp), so that a stage
# and its tests build without the others; coseg::core gathers them all.
# Installed as coseg::<stage> (cosegConfig.cmake, below).
set(COSEG_PUBLIC_INCLUDE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
function(coseg_stage name)
  file(GLOB _srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(_srcs)
    add_library(coseg_${name} STATIC ${_srcs})
    target_include_directories(coseg_${name} PUBLIC ${COSEG_PUBLIC_INCLUDE}
                               PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(coseg_${name} PUBLIC ${ARGN})
  else()
    add_library(coseg_${name} INTERFACE)
    target_include_directories(coseg_${name} INTERFACE ${COSEG_PUBLIC_INCLUDE})
    target_link_libraries(coseg_${name} INTERFACE ${ARGN})
  endif()
  set_target_properties(coseg_${name} PROPERTIES EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY COSEG_LIBRARIES coseg_${name})
endfunction()

coseg_stage(mesh Eigen3::Eigen TBB::tbb)
# glTF is read by one file of the mesh stage (gltf_io.cpp) through Debian's
# shared libtinygltf; no header of ours includes tiny_gltf.h.
if(COSEG_BUILD_FUZZ)
  # The fuzz build compiles tinygltf from its header with the same
  # instrumentation, so that the glTF targets see its coverage and ASan
  # checks its memory accesses (Debian's libtinygltf.so has neither).
  add_library(coseg_tinygltf STATIC fuzz/tinygltf.cpp)
  find_library(COSEG_STB_LIBRARY stb REQUIRED)
  target_include_directories(coseg_tinygltf SYSTEM PRIVATE ${STB_INCLUDE_DIR})
  target_link_libraries(coseg_tinygltf PUBLIC nlohmann_json::nlohmann_json ${COSEG_STB_LIBRARY})
  target_link_libraries(coseg_mesh PRIVATE $<BUILD_INTERFACE:coseg_tinygltf>)
else()
  target_link_libraries(coseg_mesh PRIVATE TinyGLTF::TinyGLTF)
endif()
coseg_stage(descriptors coseg_mesh embree Spectra::Spectra TBB::tbb)
coseg_stage(patches coseg_mesh coseg_descriptors Spectra::Spectra PkgConfig::MAXFLOW TBB::tbb)
coseg_stage(initial coseg_mesh coseg_descriptors coseg_patches TBB::tbb)
coseg_stage(refine coseg_mesh PkgConfig::MAXFLOW TBB::tbb)
coseg_stage(guided coseg_mesh coseg_descriptors coseg_refine TBB::tbb)
coseg_stage(eval coseg_mesh)
coseg_stage(synthetic coseg_mesh)
coseg_stage(render coseg_mesh nlohmann_json::nlohmann_json)
target_include_directories(coseg_render PRIVATE ${STB_INCLUDE_DIR})

# three.js for the report's 3D viewer, from the npm registry at build time
# (pinned in report/package-lock.json), inlined into report.html when written.
set(COSEG_THREE_JS "${PROJECT_BINARY_DIR}/report/node_modules/three/build/three.module.min.js")
find_program(NPM_EXECUTABLE npm)
if(NPM_EXECUTABLE)
  add_custom_command(
    OUTPUT ${COSEG_THREE_JS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/report
    COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/report/package.json ${PROJECT_SOURCE_DIR}/report/package-lock.json ${PROJECT_BINARY_DIR}/report/
    COMMAND ${NPM_EXECUTABLE} ci --prefix ${PROJECT_BINARY_DIR}/report --no-audit --no-fund --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E touch ${COSEG_THREE_JS}
    DEPENDS ${PROJECT_SOURCE_DIR}/report/package-lock.json ${PROJECT_SOURCE_DIR}/report/package.json
    COMMENT "Installing three.js for the HTML report (npm ci)")
  add_custom_target(report_assets ALL DEPENDS ${COSEG_THREE_JS})
  add_dependencies(coseg_render report_assets)
else()
  message(WARNING "npm not found: reports will be written without the 3D viewer")
endif()
target_compile_definitions(coseg_render PRIVATE COSEG_THREE_JS="${COSEG_THREE_JS}")
coseg_stage(pipeline coseg_mesh coseg_descriptors coseg_patches coseg_initial coseg_refine coseg_guided coseg_eval
            coseg_synthetic coseg_render nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)

# version() and gitCommit() (version.hpp): the commit is read at every build
# by cmake/version.cmake, which rewrites version.cpp only when it changes.
set(COSEG_VERSION_CPP ${PROJECT_BINARY_DIR}/generated/version.cpp)
add_custom_target(coseg_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${COSEG_VERSION_CPP}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${COSEG_VERSION_CPP} VERBATIM)
add_library(coseg_version STATIC ${COSEG_VERSION_CPP})
add_dependencies(coseg_version coseg_version_source)
target_include_directories(coseg_version PUBLIC ${COSEG_PUBLIC_INCLUDE})
set_target_properties(coseg_version PROPERTIES EXPORT_NAME version)
# model.coseg records the version that wrote it (src/pipeline/model.cpp).
target_link_libraries(coseg_pipeline PUBLIC coseg_version)

add_library(coseg_core INTERFACE)
target_link_libraries(coseg_core INTERFACE coseg_pipeline coseg_version)
set_target_properties(coseg_core PROPERTIES EXPORT_NAME core)
add_library(coseg::core ALIAS coseg_core)

# The labeling page (`coseg label`): its server, a library of the tool's
# own (not installed), with the page's files (label/) built in.
file(GLOB COSEG_PAGE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/label/*.html ${PROJECT_SOURCE_DIR}/label/*.js
     ${PROJECT_SOURCE_DIR}/label/*.css)
set(COSEG_PAGE_CPP ${PROJECT_BINARY_DIR}/generated/label_assets.cpp)
add_custom_command(
  OUTPUT ${COSEG_PAGE_CPP}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${COSEG_PAGE_FILES}" -DOUTPUT=${COSEG_PAGE_CPP}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed-files.cmake
  DEPENDS ${COSEG_PAGE_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed-files.cmake
  COMMENT "Building the labeling page's files into coseg" VERBATIM)
file(GLOB COSEG_LABEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/label/*.cpp)
add_library(coseg_label STATIC ${COSEG_LABEL_SOURCES} ${COSEG_PAGE_CPP})
target_include_directories(coseg_label PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coseg_label PUBLIC coseg_pipeline PkgConfig::HTTPLIB nlohmann_json::nlohmann_json fmt::fmt)

# The command-line tool: main dispatches; apps/cli.* hold what the
# subcommands share, apps/<subcommand>.cpp one subcommand each.
# The subcommands coseg-mpi runs too (run, apply, bench) and what they
# share are one library, built once for both tools.
add_library(coseg_commands STATIC apps/cli.cpp apps/run.cpp apps/apply.cpp apps/bench.cpp)
target_include_directories(coseg_commands PUBLIC ${PROJECT_SOURCE_DIR}/apps PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coseg_commands PUBLIC coseg::core CLI11::CLI11 fmt::fmt)
# CLI11 is parsed once for all the subcommands' files (STYLE.md: heavy
# template libraries stay cheap to build on two cores).
target_precompile_headers(coseg_commands PRIVATE <CLI/CLI.hpp>)
add_executable(coseg apps/main.cpp apps/demo.cpp apps/eval.cpp apps/describe.cpp apps/render.cpp apps/label.cpp)
target_include_directories(coseg PRIVATE ${PROJECT_SOURCE_DIR}/apps ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coseg PRIVATE coseg_commands coseg_label)
target_precompile_headers(coseg PRIVATE <CLI/CLI.hpp>)

# coseg-mpi (docs/mpi.md): the same run, apply and bench with the shapes
# spread over MPI ranks; built where Debian's OpenMPI is installed (make
# mpi installs it). The plain coseg does not link MPI.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only, not the deprecated C++ bindings
find_package(MPI COMPONENTS CXX)
option(COSEG_BUILD_MPI "Build coseg-mpi (needs MPI)" ${MPI_CXX_FOUND})
if(COSEG_BUILD_MPI)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "COSEG_BUILD_MPI is ON but no MPI was found (apt-get install libopenmpi-dev openmpi-bin)")
  endif()
  add_executable(coseg-mpi apps/mpi_main.cpp src/mpi/mpi_spread.cpp)
  target_include_directories(coseg-mpi PRIVATE ${PROJECT_SOURCE_DIR}/apps ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(coseg-mpi PRIVATE coseg_commands MPI::MPI_CXX)
  install(TARGETS coseg-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(COSEG_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# cmake --install build --prefix P: the tool, the headers, the static
# libraries with P/lib/cmake/coseg/cosegConfig.cmake (find_package(coseg),
# target coseg::core), the Python module (python/CMakeLists.txt) and three.js.
include(CMakePackageConfigHelpers)
get_property(_coseg_libraries GLOBAL PROPERTY COSEG_LIBRARIES)
install(TARGETS coseg RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${_coseg_libraries} coseg_version coseg_core EXPORT cosegTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/coseg DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(COSEG_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/coseg)
install(EXPORT cosegTargets NAMESPACE coseg:: DESTINATION ${COSEG_CMAKE_DIR})
configure_package_config_file(cmake/cosegConfig.cmake.in ${PROJECT_BINARY_DIR}/cosegConfig.cmake
                              INSTALL_DESTINATION ${COSEG_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cosegConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cosegConfig.cmake ${PROJECT_BINARY_DIR}/cosegConfigVersion.cmake
        DESTINATION ${COSEG_CMAKE_DIR})
if(NPM_EXECUTABLE)
  # findThreeJs (report.hpp) looks in <bin>/../share/coseg.
  install(FILES ${COSEG_THREE_JS} DESTINATION ${CMAKE_INSTALL_DATADIR}/coseg)
endif()

if(COSEG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COSEG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(COSEG_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
