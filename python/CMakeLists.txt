# SPDX-License-Identifier: GPL-3.0-or-later
# The Python module `coseg` (docs/python.md), for COSEG_PYTHON (Debian's
# /usr/bin/python3) with Debian's pybind11. numpy is needed when it runs, not
# to build it: pybind11 reaches numpy's C API at import.
set(Python3_EXECUTABLE ${COSEG_PYTHON})
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(coseg_python MODULE module.cpp convert.cpp)
target_link_libraries(coseg_python PRIVATE coseg::core)
# Keep the static libraries' symbols out of the module's dynamic symbol table.
target_link_options(coseg_python PRIVATE -Wl,--exclude-libs,ALL)
set_target_properties(coseg_python PROPERTIES OUTPUT_NAME coseg LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
install(TARGETS coseg_python LIBRARY DESTINATION ${COSEG_PYTHON_INSTALL_DIR})
