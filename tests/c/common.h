/* Helpers shared by the C tests: checked calls that print the library's message. */
#ifndef MT_TEST_COMMON_H
#define MT_TEST_COMMON_H

#include <stdio.h>
#include <stdlib.h>

#include "microtexture.h"

/* The last error of this thread, in a static buffer. */
static const char *last_error(void) {
    static char message[4096];
    if (mt_last_error(message, sizeof message) != MT_STATUS_OK) {
        return "(message longer than the test's buffer)";
    }
    return message;
}

/* Exits with the message when a call that must succeed fails. */
#define CHECK(call)                                                                     \
    do {                                                                                \
        mt_status check_status_ = (call);                                               \
        if (check_status_ != MT_STATUS_OK) {                                            \
            fprintf(stderr, "%s:%d: %s failed with status %u: %s\n", __FILE__, __LINE__, \
                    #call, (unsigned)check_status_, last_error());                      \
            exit(2);                                                                    \
        }                                                                               \
    } while (0)

static inline void *checked_malloc(size_t bytes) {
    void *memory = malloc(bytes);
    if (memory == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    return memory;
}

#endif
