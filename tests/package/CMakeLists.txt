# An outside project that uses the installed cpdip through find_package.
cmake_minimum_required(VERSION 3.25)
project(cpdip_consumer LANGUAGES CXX)
find_package(cpdip 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cpdip::cpdip)
