#version 430 core
// The mask is the depth buffer itself: nothing to shade.
void main() {
}
