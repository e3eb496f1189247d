/* A tripwire for IceT: preloaded (LD_PRELOAD) into pvbatch, these definitions
 * take the place of IceT's compositing entry points, so any frame that IceT
 * composites ends the process with exit code 3 and a message. A test that
 * renders only the SortLast view under it proves IceT took no part; the same
 * run with the stock view must trip (WILL_FAIL), which proves the wire works. */
#include <stdio.h>
#include <unistd.h>

static void trip(const char* name)
{
  fprintf(stderr, "sortlast IceT tripwire: %s was called\n", name);
  fflush(stderr);
  _exit(3);
}

void icetDrawFrame(void)
{
  trip("icetDrawFrame");
}

void icetCompositeImage(void)
{
  trip("icetCompositeImage");
}
