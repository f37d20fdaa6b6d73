// cms-ik entry point (placeholder).
int main() { return 0; }
