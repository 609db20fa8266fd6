<?xml version="1.0"?>
<opencv_storage>
<imageWidth>640</imageWidth>
<imageHeight>480</imageHeight>
<cameraMatrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    600. 0. 320. 0. 600. 240. 0. 0. 1.</data></cameraMatrix>
</opencv_storage>
