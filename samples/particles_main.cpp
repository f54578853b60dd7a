// fpc-particles: see particles.h, or run it with --help.
#include "particles.h"

int main(int argc, char** argv)
{
    fpc_samples::ParticlesScene scene;
    return fpc_samples::generator_main(scene, argc, argv);
}
