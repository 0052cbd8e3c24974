<?xml version="1.0"?>
<!-- Lets Drake's Parser resolve package://drakesynth/<file> URLs to this folder. -->
<package format="2">
  <name>drakesynth</name>
  <version>0.1.0</version>
  <description>SDFormat models of drakesynth: the 14-element planar anthropomorphic
    mechanism and the compliant acrobatic platform.</description>
  <maintainer email="drakesynth@example.org">drakesynth developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
