# Tests of SortLast::Filters through VTK / ParaView (pvbatch). Plain core tests
# are in Core/Testing. Helpers: cmake/SortLastTesting.cmake.
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")
set(cxx "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")

# Molecular spheres: PDB / Cube readers and the demo scene, parallel = serial, bad input.
foreach (np 1 2 3 4)
  sortlast_add_pvbatch_test(NAME MolecularSpheres SCRIPT ${py}/TestMolecularSpheres.py NP ${np}
    TIMEOUT 240)
endforeach ()
