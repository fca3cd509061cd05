# SPDX-License-Identifier: GPL-3.0-or-later
find_package(GTest REQUIRED)
include(GoogleTest)

# Real benchmark data: ../shared/data next to the project. The fixture below
# unpacks it into the build folder once; tests that need it skip (and say so)
# where it is absent, as on a user's machine.
set(COSEG_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared benchmark data")
set(COSEG_PSB_DIR "${PROJECT_BINARY_DIR}/psb")
set(COSEG_PSB_HUMAN_DIR "${PROJECT_BINARY_DIR}/psb-human")
add_test(NAME unpack_psb COMMAND ${PROJECT_SOURCE_DIR}/scripts/unpack-data.sh ${COSEG_SHARED_DATA} ${COSEG_PSB_DIR}
                                 ${COSEG_PSB_HUMAN_DIR})
set_tests_properties(unpack_psb PROPERTIES FIXTURES_SETUP psb)

# tests/<stage>/test_*.cpp: one executable per file, linked to its stage.
file(GLOB _stages LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(stage ${_stages})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${stage} AND TARGET coseg_${stage})
    file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/test_*.cpp)
    foreach(src ${_tests})
      get_filename_component(_name ${src} NAME_WE)
      set(_exe ${stage}_${_name})
      add_executable(${_exe} ${src})
      target_include_directories(${_exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_definitions(${_exe} PRIVATE COSEG_PSB_DIR="${COSEG_PSB_DIR}"
                                 COSEG_PSB_HUMAN_DIR="${COSEG_PSB_HUMAN_DIR}"
                                 COSEG_SHARED_DATA="${COSEG_SHARED_DATA}"
                                 COSEG_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                 COSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
      target_link_libraries(${_exe} PRIVATE coseg_${stage} GTest::gtest GTest::gtest_main)
      gtest_discover_tests(${_exe} DISCOVERY_TIMEOUT 60 PROPERTIES FIXTURES_REQUIRED psb TIMEOUT 1800)
    endforeach()
  endif()
endforeach()

# The guided stage's correspondence tests run on planted families.
target_link_libraries(guided_test_transfer PRIVATE coseg_synthetic)

# The inputs that once crashed a fuzz target (docs/robustness.md), loaded by
# tests/mesh/test_fuzz_regressions.cpp; new files are found at run time.
target_compile_definitions(mesh_test_fuzz_regressions PRIVATE
                           COSEG_FUZZ_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz-regressions")

# The smoke benchmark on real data: CI fails when quality drops. The floor is
# a few points under what the defaults measure (about 98%: Cup and Teddy);
# the ceiling on the mean Rand index error against the human segmentations
# (labels split into connected pieces) a little above it (about 6%).
set(COSEG_SMOKE_FLOOR "0.94" CACHE STRING "Minimum mean accuracy of the CI smoke benchmark")
set(COSEG_SMOKE_HUMAN_CEILING "0.07" CACHE STRING
    "Maximum mean Rand index error against the human segmentations in the CI smoke benchmark")
add_test(NAME smoke_bench COMMAND ${PROJECT_SOURCE_DIR}/scripts/smoke-bench.sh $<TARGET_FILE:coseg> ${COSEG_PSB_DIR}
                                  ${COSEG_SMOKE_FLOOR} ${COSEG_PSB_HUMAN_DIR} ${COSEG_SMOKE_HUMAN_CEILING})
set_tests_properties(smoke_bench PROPERTIES FIXTURES_REQUIRED psb SKIP_RETURN_CODE 77 TIMEOUT 1800)

# The Python module under pytest (tests/python), with Debian's python3.
# pytest makes its --basetemp but not that folder's parent, which no other
# test may have made yet on a fresh build: it is made here.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-tmp)
if(COSEG_BUILD_PYTHON)
  add_test(NAME python_module
           COMMAND ${COSEG_PYTHON} -m pytest -q -p no:cacheprovider --basetemp=${PROJECT_BINARY_DIR}/test-tmp/pytest
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES TIMEOUT 1800
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;COSEG_EXE=$<TARGET_FILE:coseg>")
  set(_consumer_python ${COSEG_PYTHON})
endif()

# The labeling page (tests/label, pytest): `coseg label`'s server, and the
# page in headless Chromium driven through the DevTools protocol.
add_test(NAME label_page
         COMMAND ${COSEG_PYTHON} -m pytest -q -p no:cacheprovider --basetemp=${PROJECT_BINARY_DIR}/test-tmp/label
                 ${CMAKE_CURRENT_SOURCE_DIR}/label)
set_tests_properties(label_page PROPERTIES TIMEOUT 1800 ENVIRONMENT "COSEG_EXE=$<TARGET_FILE:coseg>")

# coseg-mpi under mpirun (tests/mpi, pytest): the plain tool's labels at 1,
# 2 and 4 ranks, on loopback, as root where CI runs (--allow-run-as-root).
if(COSEG_BUILD_MPI)
  add_test(NAME mpi_identity
           COMMAND ${COSEG_PYTHON} -m pytest -q -p no:cacheprovider --basetemp=${PROJECT_BINARY_DIR}/test-tmp/mpi
                   ${CMAKE_CURRENT_SOURCE_DIR}/mpi)
  set_tests_properties(mpi_identity PROPERTIES FIXTURES_REQUIRED psb TIMEOUT 1800
                       ENVIRONMENT "COSEG_EXE=$<TARGET_FILE:coseg>;COSEG_MPI_EXE=$<TARGET_FILE:coseg-mpi>;MPIRUN=${MPIEXEC_EXECUTABLE};COSEG_PSB_DIR=${COSEG_PSB_DIR}")
endif()

# The installed CMake package: a project in tests/consumer finds it with
# find_package(coseg) in a fresh prefix; see tests/consumer/run.sh.
add_test(NAME cmake_consumer
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR}/test-tmp/consumer ${_consumer_python})
set_tests_properties(cmake_consumer PROPERTIES TIMEOUT 1800)
