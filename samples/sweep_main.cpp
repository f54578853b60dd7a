// fpc-sweep: see sweep.h, or run it with --help.
#include "sweep.h"

int main(int argc, char** argv)
{
    fpc_samples::SweepScene scene;
    return fpc_samples::generator_main(scene, argc, argv);
}
