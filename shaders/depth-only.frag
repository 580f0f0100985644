// No colour: with floor.vert, the floor's depth alone, to give a frame back its layer's depth where the last
// frame drew (render/renderer-layer.cpp) without copying depth, which a software renderer does per pixel in
// a shader.
in vec3 v_world;
void main() {}
