<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <SourceProxy name="MarchingCubesIsosurface" class="vtkSortLastIsosurface"
      label="Marching Cubes Isosurface">
      <Documentation
        long_help="Watertight marching-cubes isosurfaces of image data, crack-free across ranks."
        short_help="Marching-cubes isosurfaces of image data.">
        Contours a point array of image data (uniform grids of any scalar
        type, with origin, spacing and direction) into triangles with the
        SortLast marching-cubes table: ambiguous faces are always split the
        same way, so a closed isosurface is watertight (every edge shared by
        exactly two triangles) and each crossed edge has one point. A sample
        is inside when its value is at least the iso value; samples equal to
        the iso value give no zero-area triangles, NaN or infinite samples give
        no triangles in their cells. Points are double precision when single
        precision would blur the surface (large origins). In parallel each
        rank contours its own block of cells (with one ghost layer for the
        gradients), so the union over ranks is the serial surface with no
        seam. Other data types get an error: use Contour for those.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
          <Group name="filters"/>
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData"/>
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" number_of_components="1"/>
        <Documentation>Image data (vtkImageData) with at least one point
          array.</Documentation>
      </InputProperty>
      <StringVectorProperty name="ContourBy" label="Contour By"
        command="SetInputArrayToProcess" number_of_elements="5" element_types="0 0 0 0 2"
        animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array to contour (default: the active point
          scalars).</Documentation>
      </StringVectorProperty>
      <DoubleVectorProperty name="ContourValues" label="Contour Values"
        command="SetValue" set_number_command="SetNumberOfContours"
        number_of_elements="0" number_of_elements_per_command="1"
        repeat_command="1" use_index="1">
        <ArrayRangeDomain name="scalar_range">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
            <Property name="ContourBy" function="ArraySelection"/>
          </RequiredProperties>
        </ArrayRangeDomain>
        <Documentation>The iso values; one surface per value, in this order
          (points and triangles of each value are contiguous).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ComputeNormals" command="SetComputeNormals"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>Point normals from the scalar gradient (central
          differences, pointing toward lower values), as the "Normals"
          array. Continuous across ranks.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ComputeScalars" command="SetComputeScalars"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>Store the iso value of each point in an array named
          like the contoured one (for colouring several surfaces).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="InterpolateAttributes" command="SetInterpolateAttributes"
        number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>Interpolate the other point arrays of the input onto
          the surface (linearly along the cut edge).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="OutputPointsPrecision" command="SetOutputPointsPrecision"
        number_of_elements="1" default_values="2" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="2" text="Automatic"/>
          <Entry value="0" text="Single"/>
          <Entry value="1" text="Double"/>
        </EnumerationDomain>
        <Documentation>Automatic: float points while float keeps 1/4096 of
          the spacing over the data's extent, double points otherwise (e.g.
          origin 1e7 with spacing 0.01). Single or Double force it.</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="SortLast"/>
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
