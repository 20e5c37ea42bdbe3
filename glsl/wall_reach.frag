#version 430 core
// The block map is the depth buffer itself: nothing to shade.
// Macros: (none)
void main() {
}
