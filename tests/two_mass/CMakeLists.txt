# The two-mass model of Yakub et al. (2012) on every realisation (models/two_mass/README.md); its
# allocation contract is the one of every model (tests/models).
lb_add_test(two_mass_test SOURCES two_mass_test.cc LIBS lb_run)
