// fpc-reyes: see reyes.h, or run it with --help.
#include "reyes.h"

int main(int argc, char** argv)
{
    fpc_samples::ReyesScene scene;
    return fpc_samples::generator_main(scene, argc, argv);
}
