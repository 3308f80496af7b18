/* `balcal calibrate --format c` compiled for the Cortex-M4F as C99 (tests/target/): the header
   must compile with -Wdouble-promotion -Werror and bring no double arithmetic into the image. */
#include BALCAL_TARGET_GENERATED_C
typedef int balcal_generated_c_compiled; /* an ISO C translation unit is never empty */
