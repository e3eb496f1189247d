# Tests of SortLast::Filters through VTK / ParaView (pvbatch). Plain core tests
# are in Core/Testing. Helpers: cmake/SortLastTesting.cmake.
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")
set(cxx "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")

# Molecular spheres: PDB / Cube readers and the demo scene, parallel = serial, bad input.
foreach (np 1 2 3 4)
  sortlast_add_pvbatch_test(NAME MolecularSpheres SCRIPT ${py}/TestMolecularSpheres.py NP ${np}
    TIMEOUT 240)
endforeach ()

# Marching Cubes Isosurface: parallel union = serial surface (closed, no seam
# duplicates, crossed-edge count, seam normals), vs Contour, all scalar types,
# STDThread = Sequential, origin 1e7, non-image input.
foreach (np 1 2 3 4)
  set(labels slow)
  if (np EQUAL 1)
    set(labels quick)
  endif ()
  sortlast_add_pvbatch_test(NAME MarchingCubesIsosurface SCRIPT ${py}/TestMarchingCubesIsosurface.py
    NP ${np} LABELS ${labels} TIMEOUT 180)
endforeach ()

# vtkSortLastIsosurface in a plain VTK pipeline: vs vtkFlyingEdges3D, pieces
# 1..7 = serial, direction matrix, attributes, non-image input.
sortlast_add_cxx_test(NAME TestSortLastIsosurface SOURCES ${cxx}/TestSortLastIsosurface.cxx
  LIBRARIES SortLast::Filters VTK::FiltersCore VTK::ImagingCore VTK::CommonMath LABELS quick TIMEOUT 120)
