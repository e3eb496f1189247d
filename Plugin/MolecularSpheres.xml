<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <SourceProxy name="MolecularSpheres" class="vtkSortLastMolecularSpheres" label="Molecular Spheres">
      <Documentation
        long_help="Atoms as tessellated spheres (and bonds as cylinders), only as finely as an error bound needs."
        short_help="Atoms as instanced icospheres with a bounded error.">
        Turns atoms into triangles: each atom is one cached unit icosphere
        (level L: 20*4^L triangles; the tolerance modes by default the mesh
        with the fewest triangles meeting the tolerance: the convex hull of N
        spread points, 2N-4 triangles, or a geodesic sphere of frequency n,
        20*n^2 triangles) scaled by its radius and moved to its
        centre, with exact sphere normals and per-atom colours. Input: points
        as the PDB reader or the SortLast demo scene emit them (arrays radius,
        rgb_colors, atom_type, chain, residue; bonds as lines), any point set
        with a radius array, or a molecule (Gaussian Cube, XYZ, CML readers).
        The level is fixed, or chosen per atom as the smallest whose maximum
        distance to the true sphere meets a world tolerance, or a pixel
        tolerance for a given camera (near atoms get more triangles, far ones
        fewer; the bound holds for every atom up to MaxLevel). Atoms with a
        NaN, negative or zero radius or a NaN position are skipped and counted
        in one warning. Output points are float unless the coordinates need
        double to keep the error bound (e.g. offsets of 1e7). Each rank
        processes its own atoms.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
          <Group name="filters"/>
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkPointSet"/>
          <DataType value="vtkMolecule"/>
        </DataTypeDomain>
        <Documentation>Atoms: a point set (one point per atom) or a vtkMolecule.</Documentation>
      </InputProperty>

      <IntVectorProperty name="TessellationMode" command="SetTessellationMode"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Fixed Level"/>
          <Entry value="1" text="World Tolerance"/>
          <Entry value="2" text="Screen Tolerance"/>
        </EnumerationDomain>
        <Documentation>How finely to tessellate: 'Fixed Level' uses Level for
          every atom; 'World Tolerance' the smallest level whose maximum
          distance from the triangles to the true sphere is at most
          WorldTolerance; 'Screen Tolerance' the smallest level whose error is
          at most PixelTolerance pixels for the camera given below.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Level" command="SetLevel" number_of_elements="1" default_values="3">
        <IntRangeDomain name="range" min="0" max="8"/>
        <Documentation>Icosphere level of 'Fixed Level': 20*4^Level triangles
          per atom; the error for radius R is about 0.0658R, 0.0178R, 0.00453R,
          0.00114R, 0.00028R at levels 1 to 5.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="MaxLevel" command="SetMaxLevel" number_of_elements="1" default_values="6">
        <IntRangeDomain name="range" min="0" max="8"/>
        <Documentation>Highest level the tolerance modes may use (with
          geodesic frequencies: the highest frequency 2^MaxLevel, the same
          triangle count; with 'Fewest Triangles': meshes of at most
          20*4^MaxLevel triangles); atoms that would need more get it and are counted
          in a warning.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="SpherePlacement" command="SetSpherePlacement"
        number_of_elements="1" default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Inscribed"/>
          <Entry value="1" text="Balanced"/>
          <Entry value="2" text="Auto"/>
        </EnumerationDomain>
        <Documentation>'Inscribed': the sphere's points lie on the true
          sphere and the triangles inside it (the error is one-sided).
          'Balanced': the points are pushed out just enough that the
          triangles straddle the true sphere, which halves the maximum
          distance for the same triangles (so the tolerance modes need about
          half the triangles); the mesh then pokes out of the true sphere by
          up to that distance. 'Auto' (the default): 'Balanced' in the
          tolerance modes, whose tolerance is a two-sided distance bound, and
          'Inscribed' at a fixed level.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="SphereFamily" command="SetSphereFamily"
        number_of_elements="1" default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Icosphere Levels"/>
          <Entry value="1" text="Geodesic Frequencies"/>
          <Entry value="2" text="Fewest Triangles"/>
        </EnumerationDomain>
        <Documentation>Which meshes the tolerance modes choose from.
          'Fewest Triangles' (the default): the mesh with the fewest triangles
          meeting the tolerance among the convex hulls of 4 to 64 points spread
          over the sphere (2N-4 triangles: 4, 6, ..., 124) and the geodesic
          frequencies below (up to the triangles of level MaxLevel); the hulls
          serve coarse tolerances, where the geodesic counts 20, 80, 180 are far
          apart. 'Geodesic Frequencies': the icosahedron with every face
          split into n*n triangles (20*n^2 triangles, n from 1 to 2^MaxLevel),
          so the triangle count follows the tolerance closely, with about 12%
          less error than the icosphere for the same triangles. 'Icosphere
          Levels': levels 0 to MaxLevel (steps of 4x). 'Fixed Level' always
          uses the icosphere of Level.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="WorldTolerance" command="SetWorldTolerance"
        number_of_elements="1" default_values="0.01">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>'World Tolerance': maximum distance from any triangle to
          the true sphere, in world units (Angstrom for PDB files).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="PixelTolerance" command="SetPixelTolerance"
        number_of_elements="1" default_values="0.5">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>'Screen Tolerance': maximum error in pixels, bounded for
          every point of every atom for the camera below.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraPosition" command="SetCameraPosition"
        number_of_elements="3" default_values="0 0 100">
        <Documentation>'Screen Tolerance': the eye position (the view's camera
          position).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraFocalPoint" command="SetCameraFocalPoint"
        number_of_elements="3" default_values="0 0 0">
        <Documentation>'Screen Tolerance': the camera's focal point, which gives
          the view direction (depths are measured along it).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraViewAngle" command="SetCameraViewAngle"
        number_of_elements="1" default_values="30">
        <DoubleRangeDomain name="range" min="0.01" max="179"/>
        <Documentation>'Screen Tolerance': vertical view angle in degrees
          (perspective).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ViewportHeight" command="SetViewportHeight"
        number_of_elements="1" default_values="1080">
        <IntRangeDomain name="range" min="1"/>
        <Documentation>'Screen Tolerance': viewport height in pixels.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ParallelProjection" command="SetParallelProjection"
        number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>'Screen Tolerance': parallel instead of perspective
          projection (then ParallelScale, not the view angle and distance,
          sets the scale).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="ParallelScale" command="SetParallelScale"
        number_of_elements="1" default_values="1">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>'Screen Tolerance' with parallel projection: half the
          viewport height in world units (the camera's ParallelScale).</Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="RadiusMode" command="SetRadiusMode"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Array"/>
          <Entry value="1" text="Van der Waals"/>
          <Entry value="2" text="Covalent"/>
        </EnumerationDomain>
        <Documentation>Where the radius comes from: the array RadiusArrayName
          (first component), or the element's van der Waals or covalent radius
          (periodic table, from atom_type or the molecule's atomic numbers).
          A missing array falls back to van der Waals radii with a warning;
          without atomic numbers either the output is empty with an error.</Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="RadiusArrayName" command="SetRadiusArrayName"
        number_of_elements="1" default_values="radius">
        <Documentation>Name of the radius array of RadiusMode 'Array' (the PDB
          reader's is "radius", 3 identical components).</Documentation>
      </StringVectorProperty>
      <DoubleVectorProperty name="RadiusScale" command="SetRadiusScale"
        number_of_elements="1" default_values="1">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Radii are multiplied by this (e.g. 0.3 for ball and stick).</Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="GenerateColors" command="SetGenerateColors"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>Produce the per-atom "Colors" point array (unsigned char
          RGB, the active scalars: shown as is with Map Scalars off).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ColorMode" command="SetColorMode"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Array"/>
          <Entry value="1" text="Element"/>
          <Entry value="2" text="Chain"/>
          <Entry value="3" text="Residue"/>
          <Entry value="4" text="Random"/>
        </EnumerationDomain>
        <Documentation>Atom colours: from ColorArrayName (3 components, or
          categories for 1 component), the element's CPK colour, one colour per
          chain or residue (arrays "chain", "residue"), or random per atom
          (from its position and Seed, the same on any number of ranks). A
          missing array falls back to element colours with a warning.</Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="ColorArrayName" command="SetColorArrayName"
        number_of_elements="1" default_values="rgb_colors">
        <Documentation>Name of the colour array of ColorMode 'Array'.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="Seed" command="SetSeed" number_of_elements="1" default_values="1">
        <Documentation>Seed of ColorMode 'Random'.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="GenerateNormals" command="SetGenerateNormals"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>Produce exact sphere (and cylinder) normals, float, as
          the point array "Normals".</Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="GenerateBonds" command="SetGenerateBonds"
        number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>Bonds (the input's line cells, or the molecule's bonds)
          as open cylinders, each half coloured like its atom.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="BondRadius" command="SetBondRadius"
        number_of_elements="1" default_values="0.15">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Radius of the bond cylinders in world units (not scaled
          by RadiusScale).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="BondResolution" command="SetBondResolution"
        number_of_elements="1" default_values="8">
        <IntRangeDomain name="range" min="3" max="1024"/>
        <Documentation>Sides of each bond cylinder (4 * BondResolution
          triangles per bond).</Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="OutputPointsPrecision" command="SetOutputPointsPrecision"
        number_of_elements="1" default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Automatic"/>
          <Entry value="1" text="Float"/>
          <Entry value="2" text="Double"/>
        </EnumerationDomain>
        <Documentation>Automatic: float points unless float rounding of the
          coordinates could add more than 5% of the smallest error bound (then
          double). Float halves the bytes; Double keeps accuracy far from the
          origin.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfThreads" command="SetNumberOfThreads"
        number_of_elements="1" default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="256"/>
        <Documentation>Threads generating the triangles on each rank (0: all
          cores).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PopulateOutput" command="SetPopulateOutput"
        number_of_elements="1" default_values="1" panel_visibility="advanced">
        <BooleanDomain name="bool"/>
        <Documentation>Map the fresh output memory with one
          madvise(MADV_POPULATE_WRITE) call per array range and thread before
          writing it (Linux 5.14 or later; elsewhere no effect): the same
          output, about half the page-fault cost, which bounds this filter's
          speed.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ReuseOutputMemory" command="SetReuseOutputMemory"
        number_of_elements="1" default_values="1" panel_visibility="advanced">
        <BooleanDomain name="bool"/>
        <Documentation>Re-execution with the same output sizes (e.g. molecular
          dynamics time steps) writes into the previous output's arrays instead
          of fresh memory, but only into arrays that nothing else holds any
          more (a representation or filter that shallow-copied the output
          keeps its arrays, and fresh ones are made) and that were not
          modified since; unchanged connectivity (and normals without bonds)
          is not rewritten. The output equals a fresh execution's.</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="SortLast"/>
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
