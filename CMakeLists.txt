# SPDX-License-Identifier: Zlib
# pepfap for CMake users.
#
#   Plain CMake (host, arm-none-eabi, the Pico SDK, Zephyr's CMake...):
#       add_subdirectory(path/to/pepfap)
#       target_link_libraries(app PRIVATE pepfap)        # or pepfap::pepfap
#   ESP-IDF: put (or symlink) this folder in your project's components/ as "pepfap"; the same file
#   registers it as a component (idf_component_register) when ESP_PLATFORM is set.
#
# The source list is the one pepfap.mk gives Makefile users (read from it, so there is one list).
cmake_minimum_required(VERSION 3.13)

file(STRINGS "${CMAKE_CURRENT_LIST_DIR}/include/pepfap.h" _pepfap_v REGEX "^#define PEPFAP_VERSION_STRING ")
string(REGEX REPLACE ".*\"([0-9.]+)\".*" "\\1" PEPFAP_VERSION "${_pepfap_v}")

# Sources: every src/*.c named in pepfap.mk's feature lists.
file(READ "${CMAKE_CURRENT_LIST_DIR}/pepfap.mk" _pepfap_mk)
string(REGEX MATCHALL "[a-z_0-9]+\\.c" _pepfap_files "${_pepfap_mk}")
list(REMOVE_DUPLICATES _pepfap_files)
set(PEPFAP_SOURCES "")
foreach(_f IN LISTS _pepfap_files)
  list(APPEND PEPFAP_SOURCES "${CMAKE_CURRENT_LIST_DIR}/src/${_f}")
endforeach()

if(ESP_PLATFORM)
  idf_component_register(SRCS ${PEPFAP_SOURCES} INCLUDE_DIRS "include" PRIV_INCLUDE_DIRS "src")
  return()
endif()

project(pepfap VERSION ${PEPFAP_VERSION} LANGUAGES C)

add_library(pepfap STATIC ${PEPFAP_SOURCES})
add_library(pepfap::pepfap ALIAS pepfap)
target_include_directories(pepfap PUBLIC "${CMAKE_CURRENT_LIST_DIR}/include" PRIVATE "${CMAKE_CURRENT_LIST_DIR}/src")
set_target_properties(pepfap PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
