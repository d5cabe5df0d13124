# SPDX-License-Identifier: Zlib
# A CMake project that uses pepfap as a firmware project would: add_subdirectory + the target.
cmake_minimum_required(VERSION 3.13)
project(pepfap_consumer C)
set(PEPFAP_DIR "${CMAKE_CURRENT_LIST_DIR}/../.." CACHE PATH "pepfap source tree")
add_subdirectory("${PEPFAP_DIR}" pepfap)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE pepfap::pepfap)
