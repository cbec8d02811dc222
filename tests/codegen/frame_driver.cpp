// A host driver of the generated pose-link parser (src/uart_frame.cpp): it feeds stdin to
// dsm_frame_feed byte by byte and prints each result but MORE, then the counters.
#include <stdio.h>

#include "uart_frame.hpp"

int main() {
    dsm_frame_state state;
    dsm_frame_init(&state);
    dsm_pose pose = {0, 0, 0, 0};
    int c;
    while ((c = getchar()) != EOF) {
        const uint8_t result = dsm_frame_feed(&state, static_cast<uint8_t>(c), &pose);
        if (result == DSM_FRAME_POSE) {
            printf("pose %ld %ld %ld %lu\n", static_cast<long>(pose.x), static_cast<long>(pose.y),
                   static_cast<long>(pose.psi), static_cast<unsigned long>(pose.seq));
        } else if (result != DSM_FRAME_MORE) {
            printf("drop %u\n", static_cast<unsigned>(result));
        }
    }
    printf("counters %lu %lu %lu %lu\n", static_cast<unsigned long>(state.frames_ok),
           static_cast<unsigned long>(state.frames_bad_crc), static_cast<unsigned long>(state.frames_bad_length),
           static_cast<unsigned long>(state.bytes_skipped));
    return dsm_frame_feed(nullptr, 0, &pose) == DSM_FRAME_ARGUMENT ? 0 : 1;
}
