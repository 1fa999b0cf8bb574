// Compiled into a program built against an installed pulsevs (pulsevsConfig.cmake adds it to
// pulsevs::io's interface, with the install's own prefix): the libraries then find their
// assets where the install put them (io::AssetsRoot). The build tree does not use it.
extern "C" const char* pulsevs_installed_assets_dir() { return PULSEVS_INSTALLED_ASSETS_DIR; }
