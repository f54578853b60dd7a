// fpc-polygon: see polygon.h, or run it with --help.
#include "polygon.h"

int main(int argc, char** argv)
{
    fpc_samples::PolygonScene scene;
    return fpc_samples::generator_main(scene, argc, argv);
}
