# The Python extension module `quasigran` (docs/python.md): the C++ bindings `_quasigran` and the
# pure-Python layer, laid out as a package in ${CMAKE_BINARY_DIR}/python/quasigran/ so that
#   PYTHONPATH=build/python python3 -c "import quasigran"
# works from the build tree; `cmake --install` copies the package into Python's site directory.
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "Python module quasigran: skipped (needs Python 3 with its development files and "
                 "pybind11: Debian packages python3-dev pybind11-dev, see scripts/install-deps.sh)")
  return()
endif()

set(QG_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/quasigran)
file(GLOB QG_PYTHON_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no link-time optimization (the library is not built for it) and no stripping.
pybind11_add_module(_quasigran MODULE NO_EXTRAS ${QG_PYTHON_BINDINGS})
target_link_libraries(_quasigran PRIVATE quasigran_lib)
target_compile_options(_quasigran PRIVATE ${QG_WARNINGS})
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(_quasigran PRIVATE -Wno-maybe-uninitialized)  # GCC bug 105593, as above
endif()
set_target_properties(_quasigran PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${QG_PYTHON_PACKAGE_DIR}
                                            CXX_VISIBILITY_PRESET hidden)

# The pure-Python files of the package, copied (re-copied when they change).
file(GLOB QG_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/quasigran/*.py)
foreach(f ${QG_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${QG_PYTHON_PACKAGE_DIR}/${name} COPYONLY)
endforeach()

# Installed into Python's platform site directory unless QG_PYTHON_INSTALL_DIR says otherwise.
set(QG_PYTHON_INSTALL_DIR "${Python3_SITEARCH}" CACHE PATH
    "directory that receives the Python package quasigran/ on cmake --install")
install(TARGETS _quasigran LIBRARY DESTINATION ${QG_PYTHON_INSTALL_DIR}/quasigran)
install(FILES ${QG_PYTHON_FILES} DESTINATION ${QG_PYTHON_INSTALL_DIR}/quasigran)

# The pytest suite (tests/python), run by ctest: one thread, as the GoogleTest tests. It needs an
# interpreter of the module's Python version with pytest and numpy: the one found above, else
# the system's /usr/bin/python3 (where python3 on PATH is another installation, e.g. pyenv's,
# without Debian's python3-pytest and python3-numpy).
set(qg_test_python "")
foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
  if(NOT qg_test_python AND EXISTS ${candidate})
    execute_process(COMMAND ${candidate} -c
                    "import sys, pytest, numpy; sys.exit(sys.version_info[:2] != (${Python3_VERSION_MAJOR}, ${Python3_VERSION_MINOR}))"
                    RESULT_VARIABLE qg_rc OUTPUT_QUIET ERROR_QUIET)
    if(qg_rc EQUAL 0)
      set(qg_test_python ${candidate})
    endif()
  endif()
endforeach()
# -DQG_PYTHON_TEST_EXECUTABLE=... names it instead.
if(NOT QG_PYTHON_TEST_EXECUTABLE)
  set(QG_PYTHON_TEST_EXECUTABLE "${qg_test_python}")
endif()
if(QG_PYTHON_TEST_EXECUTABLE)
  add_test(NAME python.pytest
           COMMAND ${QG_PYTHON_TEST_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT
      "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1;QG_CLI=$<TARGET_FILE:quasigran>;QG_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
  # (OPENBLAS_NUM_THREADS: CHOLMOD and SPQR call BLAS; threaded OpenBLAS, which hypre links,
  # would sum in a different order from one run to the next, and the CLI-versus-Python
  # comparisons are bit for bit.)
  # A Python scene that imports the module, run by `quasigran run` (which starts python3 from
  # PATH: the test interpreter's directory goes first).
  get_filename_component(qg_test_python_dir ${QG_PYTHON_TEST_EXECUTABLE} DIRECTORY)
  add_test(NAME cli.scene_python_module
           COMMAND ${CMAKE_COMMAND} -E env "PATH=${qg_test_python_dir}:$ENV{PATH}"
                   $<TARGET_FILE:quasigran> run ${PROJECT_SOURCE_DIR}/tests/scenes/moduli_scene.py)
  set_tests_properties(cli.scene_python_module PROPERTIES ENVIRONMENT
      "OMP_NUM_THREADS=1;QG_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
else()
  message(STATUS "Python tests: not registered (no Python ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR} with "
                 "pytest and numpy: Debian packages python3-pytest python3-numpy)")
endif()
