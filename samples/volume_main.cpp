// fpc-volume: see volume.h, or run it with --help.
#include "volume.h"

int main(int argc, char** argv)
{
    fpc_samples::VolumeScene scene;
    return fpc_samples::generator_main(scene, argc, argv);
}
