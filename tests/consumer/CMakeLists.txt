# SPDX-License-Identifier: GPL-3.0-or-later
# A project that uses an installed coseg, as a user's would (docs/install.md):
#   cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=P && cmake --build B
cmake_minimum_required(VERSION 3.25)
project(coseg_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(coseg 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE coseg::core)
