// placeholder main: replaced by the command line
#include <iostream>
int main() { std::cerr << "triaxkit: not built yet\n"; return 1; }
