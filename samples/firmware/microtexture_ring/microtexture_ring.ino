// microtexture LED ring firmware: 16 WS2812 (NeoPixel) LEDs on one data pin — two 8-LED rings
// chained (the high ring's DOUT into the low ring's DIN: LEDs 0-7 high, 8-15 low) — driven one at
// a time by the host over a line-based serial protocol (see ../README.md). Protocol version 1.
// A one-ring scanner runs it unchanged (its profile names LEDs 0-7 only) or with LED_COUNT 8.
//
// Safety first: every LED is off after reset, on every (re)connection (opening the port resets
// most Arduinos through DTR), and when no command has arrived for WATCHDOG_MS.

#include <Adafruit_NeoPixel.h>

static const uint8_t DATA_PIN = 6;
static const uint8_t LED_COUNT = 16;
static const unsigned long BAUD = 115200;
static const unsigned long WATCHDOG_MS = 5000;
static const uint8_t MAX_LINE = 64;
static const char *FIRMWARE_VERSION = "1.0.0";
static const uint8_t PROTOCOL_VERSION = 1;

Adafruit_NeoPixel ring(LED_COUNT, DATA_PIN, NEO_GRB + NEO_KHZ800);
char line[MAX_LINE + 1];
uint8_t length = 0;
bool overflow = false;
unsigned long lastCommand = 0;
bool anyOn = false;

void allOff() {
  ring.clear();
  ring.show();
  anyOn = false;
}

void setup() {
  ring.begin();
  allOff();
  Serial.begin(BAUD);
  Serial.println(F("EVENT READY"));
  lastCommand = millis();
}

// Parses a decimal number in [0, max] from *cursor, advancing it; false on anything else.
bool number(char **cursor, long max, long *out) {
  while (**cursor == ' ') (*cursor)++;
  if (**cursor < '0' || **cursor > '9') return false;
  long value = 0;
  while (**cursor >= '0' && **cursor <= '9') {
    value = value * 10 + (**cursor - '0');
    if (value > max) return false;
    (*cursor)++;
  }
  *out = value;
  return true;
}

void handle(char *command) {
  if (strcmp(command, "HELLO") == 0) {
    allOff();  // a new host session starts dark
    Serial.print(F("MICROTEXTURE-RING "));
    Serial.print(PROTOCOL_VERSION);
    Serial.print(F(" LEDS "));
    Serial.print(LED_COUNT);
    Serial.print(F(" FIRMWARE "));
    Serial.println(FIRMWARE_VERSION);
  } else if (strcmp(command, "OFF") == 0) {
    allOff();
    Serial.println(F("OK OFF"));
  } else if (strcmp(command, "PING") == 0) {
    Serial.println(F("OK PING"));
  } else if (strncmp(command, "LED ", 4) == 0) {
    char *cursor = command + 4;
    long index, red, green, blue;
    if (!number(&cursor, 255, &index) || !number(&cursor, 255, &red) ||
        !number(&cursor, 255, &green) || !number(&cursor, 255, &blue) || *cursor != '\0') {
      Serial.println(F("ERR SYNTAX expected LED <index> <red> <green> <blue>, each 0-255"));
      return;
    }
    if (index >= LED_COUNT) {
      Serial.print(F("ERR RANGE LED index "));
      Serial.print(index);
      Serial.print(F(" but the ring has "));
      Serial.println(LED_COUNT);
      return;
    }
    ring.setPixelColor(index, ring.Color(red, green, blue));
    ring.show();
    anyOn = anyOn || red || green || blue;
    Serial.print(F("OK LED "));
    Serial.println(index);
  } else {
    Serial.print(F("ERR UNKNOWN "));
    Serial.println(command);
  }
}

void loop() {
  while (Serial.available() > 0) {
    char c = Serial.read();
    if (c == '\r') continue;
    if (c == '\n') {
      line[length] = '\0';
      lastCommand = millis();
      if (overflow) {
        Serial.println(F("ERR LENGTH line longer than 64 characters"));
      } else if (length > 0) {
        handle(line);
      }
      length = 0;
      overflow = false;
    } else if (length < MAX_LINE) {
      line[length++] = c;
    } else {
      overflow = true;
    }
  }
  if (anyOn && millis() - lastCommand > WATCHDOG_MS) {
    allOff();
    Serial.println(F("EVENT WATCHDOG"));
  }
}
