# SPDX-License-Identifier: GPL-3.0-or-later
# libFuzzer targets (docs/robustness.md), built with COSEG_BUILD_FUZZ=ON:
# one per reader, fuzz_<name> parsing its input as a file of that format, and
# fuzz_describe from an OFF file to the descriptors and a refinement step,
# fuzz_model from a model.coseg file to the labels of a fixed shape.
# fuzz/run.sh runs them; their seed corpora are fuzz/corpus/<name>/.
set(COSEG_FUZZ_LOADERS off obj ply_ascii ply_binary stl_ascii stl_binary gltf glb)
set(_format_off .off)
set(_format_obj .obj)
set(_format_ply_ascii .ply)
set(_format_ply_binary .ply)
set(_format_stl_ascii .stl)
set(_format_stl_binary .stl)
set(_format_gltf .gltf)
set(_format_glb .glb)
set(_targets)
foreach(name ${COSEG_FUZZ_LOADERS})
  add_executable(fuzz_${name} fuzz_loader.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE COSEG_FUZZ_FORMAT="${_format_${name}}")
  target_link_libraries(fuzz_${name} PRIVATE coseg_mesh)
  list(APPEND _targets fuzz_${name})
endforeach()
# The binary targets also try their input with the size field of the header
# made right, so that mutations of the body reach the binary reader.
target_compile_definitions(fuzz_stl_binary PRIVATE COSEG_FUZZ_STL_BINARY)
target_compile_definitions(fuzz_glb PRIVATE COSEG_FUZZ_GLB)

add_executable(fuzz_describe fuzz_describe.cpp)
target_link_libraries(fuzz_describe PRIVATE coseg_descriptors coseg_refine TBB::tbb)
list(APPEND _targets fuzz_describe)

# The model reader (model.coseg), and labeling a fixed shape with what it read.
add_executable(fuzz_model fuzz_model.cpp)
target_link_libraries(fuzz_model PRIVATE coseg_pipeline TBB::tbb)
list(APPEND _targets fuzz_model)

foreach(t ${_targets})
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_targets DEPENDS ${_targets})
