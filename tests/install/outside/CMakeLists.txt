# A project outside rhomp's tree that uses the installed package (tests/install/test_install.sh).
cmake_minimum_required(VERSION 3.22)
project(rhomp_outside LANGUAGES CXX)
find_package(rhomp 0.1 CONFIG REQUIRED)
add_executable(outside main.cpp)
target_link_libraries(outside PRIVATE rhomp::rhomp)
