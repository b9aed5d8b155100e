# A downstream project: uses the installed bipedpbc package through find_package.
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH=<bipedpbc install prefix>
cmake_minimum_required(VERSION 3.18)
project(bipedpbc_example LANGUAGES CXX)

find_package(bipedpbc REQUIRED)

add_executable(bipedpbc_example main.cpp)
target_link_libraries(bipedpbc_example PRIVATE bipedpbc::bipedpbc)
