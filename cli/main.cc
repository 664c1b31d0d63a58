#include "cli/app.h"
#include "common/blas_env.h"

int main(int argc, char** argv) {
  skysep::EnsureFastBlasEnvironment(argv);
  return skysep::cli::Main(argc, argv);
}
