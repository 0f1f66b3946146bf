"""The MOTION runtime: bodies, the pose of a scene, the MOTION instruction set as
text and bytecode, and the virtual machine that turns instructions into frames.

The runtime never imports the compiler (`mop.*` outside `mop.runtime`)."""
