/*
 * fw_board_host.c - the example firmware's board on a workstation: there is
 * no timer interrupt, so each wait runs one tick itself. Time is simulated:
 * the schedule plays as fast as the host runs it, tick by tick, and prints
 * the same edges as on the flight processor.
 */
#include <stdint.h>

#include "fw_board.h"

static int fw_running;

int fw_board_start_ticks(uint32_t rate_hz)
{
    fw_running = rate_hz != 0u;
    return fw_running ? 0 : 1;
}

void fw_board_wait(void)
{
    if (fw_running) {
        fw_tick();
    }
}

void fw_board_stop_ticks(void)
{
    fw_running = 0;
}
