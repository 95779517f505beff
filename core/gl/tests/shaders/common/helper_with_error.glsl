// A helper with a deliberate error on line 4, to test that errors in included files name them.
#include "common/constants.glsl"
float helper(float x) {
    return x * missing_symbol;
}
