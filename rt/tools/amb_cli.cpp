#include <cstdio>
int main() { std::puts("amb: CLI under construction in this commit"); return 2; }
