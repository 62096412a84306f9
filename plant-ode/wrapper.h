#include <ode/ode.h>
#include <ode/threading_impl.h>
