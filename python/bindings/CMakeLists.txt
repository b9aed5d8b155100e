find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core MODULE module.cpp convert.cpp model.cpp gait.cpp control.cpp)
target_link_libraries(_core PRIVATE bipedpbc::bipedpbc)
install(TARGETS _core LIBRARY DESTINATION bipedpbc COMPONENT python)
